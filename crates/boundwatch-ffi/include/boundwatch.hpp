// boundwatch: the C interface wrapped for C++17 (header only, over boundwatch.h).
//
// Each handle is owned by one move-only object that frees it; a failed call throws
// boundwatch::Error (the status and the library's message). A Runtime owns its record's storage
// and returns the record it filled; update() allocates nothing. Threads and lifetimes as in
// boundwatch.h: System and Gain may be shared between threads, Runtime and Rows are used by one
// thread at a time.
#ifndef BOUNDWATCH_HPP
#define BOUNDWATCH_HPP

#include "boundwatch.h"

#include <memory>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

namespace boundwatch {

/// A failed call: its status and message.
class Error : public std::runtime_error {
  public:
    Error(bw_status status, const char *message) : std::runtime_error(message), status_(status) {}
    bw_status status() const noexcept { return status_; }

  private:
    bw_status status_;
};

namespace detail {
inline void check(bw_status status, const char *message) {
    if (status != BW_OK) {
        throw Error(status, message);
    }
}
inline void check(bw_status status) { check(status, bw_last_error()); }
struct FreeSystem {
    void operator()(bw_system *h) const noexcept { bw_system_free(h); }
};
struct FreeGain {
    void operator()(bw_gain *h) const noexcept { bw_gain_free(h); }
};
struct FreeRuntime {
    void operator()(bw_runtime *h) const noexcept { bw_runtime_free(h); }
};
struct FreeRows {
    void operator()(bw_rows *h) const noexcept { bw_rows_free(h); }
};
} // namespace detail

/// A validated system file with its network.
class System {
  public:
    /// Reads the system file at `path`; a non-empty `network` replaces its network.file.
    explicit System(const std::string &path, const std::string &network = {}) {
        bw_system *h = nullptr;
        detail::check(bw_system_load(path.c_str(), network.empty() ? nullptr : network.c_str(), &h));
        handle_.reset(h);
    }
    /// Parses system-file text with the network's bytes in `format` ("onnx", "json", "nnet").
    System(std::string_view toml, const std::vector<unsigned char> &network, const std::string &format) {
        bw_system *h = nullptr;
        detail::check(bw_system_from_memory(toml.data(), toml.size(), network.data(), network.size(), format.c_str(), &h));
        handle_.reset(h);
    }
    const bw_system *get() const noexcept { return handle_.get(); }

  private:
    std::unique_ptr<bw_system, detail::FreeSystem> handle_;
};

/// A verified observer gain for one system.
class Gain {
  public:
    /// Designs the gain by the system file's [design] section (a start-up call).
    static Gain design(const System &system) {
        bw_gain *h = nullptr;
        detail::check(bw_gain_design(system.get(), &h));
        return Gain(h);
    }
    /// Verifies a given L (states × outputs, row-major).
    static Gain verify(const System &system, const std::vector<double> &l, size_t rows, size_t cols) {
        bw_gain *h = nullptr;
        detail::check(bw_gain_verify(system.get(), l.data(), rows, cols, &h));
        return Gain(h);
    }
    bw_gain_summary summary() const {
        bw_gain_summary s{};
        detail::check(bw_gain_info(handle_.get(), &s));
        return s;
    }
    const bw_gain *get() const noexcept { return handle_.get(); }

  private:
    explicit Gain(bw_gain *h) : handle_(h) {}
    std::unique_ptr<bw_gain, detail::FreeGain> handle_;
};

/// The run-time monitor of one stream, with its record.
class Runtime {
  public:
    Runtime(const System &system, const Gain &gain) {
        bw_runtime *h = nullptr;
        detail::check(bw_runtime_new(system.get(), gain.get(), &h));
        handle_.reset(h);
        detail::check(bw_runtime_dims(h, &dims_));
        size_t bytes = 0, json = 0;
        detail::check(bw_record_storage(h, &bytes));
        storage_.assign(bytes / sizeof(double) + 1, 0.0);
        detail::check(bw_record_bind(h, &record_, storage_.data(), storage_.size() * sizeof(double)));
        detail::check(bw_runtime_json_capacity(h, &json));
        json_.assign(json + 1, '\0');
    }
    const bw_dims &dims() const noexcept { return dims_; }

    /// One sample (u and candidate may be null); throws Error when the runtime refuses it
    /// (the monitor is then as it was). Allocation-free.
    const bw_record &update(double t, const double *y, const double *u = nullptr, const double *candidate = nullptr) {
        bw_runtime *h = handle_.get();
        detail::check(bw_runtime_update(h, t, y, u, candidate, &record_), bw_runtime_error(h));
        return record_;
    }
    /// The same as a status: BW_OK, or the refusal (its message in error()).
    bw_status try_update(double t, const double *y, const double *u = nullptr, const double *candidate = nullptr) {
        return bw_runtime_update(handle_.get(), t, y, u, candidate, &record_);
    }
    void skip(double t) { detail::check(bw_runtime_skip(handle_.get(), t), bw_runtime_error(handle_.get())); }
    const bw_record &record() const noexcept { return record_; }
    const char *error() const noexcept { return bw_runtime_error(handle_.get()); }

    /// The last record's JSON line (newline included); valid until the next call.
    std::string_view json(std::string_view t_text = {}) {
        size_t n = 0;
        bw_runtime *h = handle_.get();
        const char *text = t_text.empty() ? nullptr : t_text.data();
        bw_status status = bw_runtime_record_json(h, text, t_text.size(), json_.data(), json_.size(), &n);
        if (status == BW_ERR_BUFFER) {
            // a time written with very many digits (it is echoed as given)
            json_.resize(n + 1);
            status = bw_runtime_record_json(h, text, t_text.size(), json_.data(), json_.size(), &n);
        }
        detail::check(status, bw_runtime_error(h));
        return std::string_view(json_.data(), n);
    }
    bw_runtime *get() noexcept { return handle_.get(); }

  private:
    std::unique_ptr<bw_runtime, detail::FreeRuntime> handle_;
    bw_dims dims_{};
    bw_record record_{};
    std::vector<double> storage_;
    std::vector<char> json_;
};

/// The CSV rows of one runtime's stream, line by line.
class Rows {
  public:
    explicit Rows(Runtime &runtime) {
        bw_rows *h = nullptr;
        detail::check(bw_rows_new(runtime.get(), &h));
        handle_.reset(h);
    }
    /// Reads one line (without its newline); throws Error for a header the runtime cannot follow.
    bw_row line(std::string_view text) {
        bw_row row{};
        detail::check(bw_rows_line(handle_.get(), text.data(), text.size(), &row), bw_rows_error(handle_.get()));
        return row;
    }

  private:
    std::unique_ptr<bw_rows, detail::FreeRows> handle_;
};

/// The error record `{"line":N,"error":"problem"}` and a newline.
inline std::string error_json(uint64_t line, const char *problem) {
    size_t n = 0;
    bw_error_json(line, problem, nullptr, 0, &n);
    std::string text(n + 1, '\0');
    detail::check(bw_error_json(line, problem, text.data(), text.size(), &n));
    text.resize(n);
    return text;
}

} // namespace boundwatch

#endif // BOUNDWATCH_HPP
