//! `bw_system` (a validated system file) and `bw_gain` (a verified gain for it).

use crate::guard::{bw_status, call, give, slice_arg, text_arg, Failure, Outcome};
use boundwatch::config::SystemFile;
use boundwatch::design::{design, Gain};
use boundwatch::io::{parse_json_network, parse_nnet, parse_onnx};
use nalgebra::DMatrix;
use std::ffi::c_char;
use std::path::Path;

/// A validated system file with its network. Immutable: it may be shared between threads.
pub struct bw_system {
    pub(crate) spec: SystemFile,
}

/// A verified observer gain for one system. Immutable: it may be shared between threads.
pub struct bw_gain {
    /// The gain, bound to the model it was verified for ([`Gain::check_model`] when a runtime
    /// is built).
    pub(crate) gain: Gain,
}

/// Facts of a verified gain.
#[repr(C)]
#[derive(Debug, Clone, Copy, Default)]
pub struct bw_gain_summary {
    /// Rows of L (states n).
    pub states: usize,
    /// Columns of L (outputs p).
    pub outputs: usize,
    /// A rigorous upper bound on the spectral radius of |A − L C| (< 1).
    pub spectral_radius: f64,
    /// The same with the network's interval gain from the state included.
    pub coupled_spectral_radius: f64,
    /// The H∞ gain of the width dynamics with this L.
    pub hinf_gain: f64,
    /// The smallest entry of A − L C.
    pub min_ao: f64,
}

/// Reads the system file at `path` (UTF-8, NUL-terminated); `network_path` (or NULL) replaces
/// the file's `network.file` (chosen by extension: .onnx, .json, .nnet). On success `*out` is a
/// new system, to be released with `bw_system_free`.
#[no_mangle]
pub extern "C" fn bw_system_load(
    path: *const c_char,
    network_path: *const c_char,
    out: *mut *mut bw_system,
) -> bw_status {
    call(|| {
        let out = out_arg(out)?;
        let path = text_arg(path, "path")?;
        let network = if network_path.is_null() { None } else { Some(text_arg(network_path, "network_path")?) };
        let spec = SystemFile::load(Path::new(path), network.map(Path::new))?;
        give(out, bw_system { spec });
        Ok(())
    })
}

/// Parses system-file text (`toml_len` bytes of UTF-8, no NUL needed) with the network given as
/// `network_len` bytes in `network_format` ("onnx", "json" or "nnet", NUL-terminated); the
/// network replaces the file's `network.file`. With `network` NULL the file's own `network`
/// section is used: `network.file` then resolves against the working directory. On success
/// `*out` is a new system, to be released with `bw_system_free`.
#[no_mangle]
pub extern "C" fn bw_system_from_memory(
    toml: *const c_char,
    toml_len: usize,
    network: *const u8,
    network_len: usize,
    network_format: *const c_char,
    out: *mut *mut bw_system,
) -> bw_status {
    call(|| {
        let out = out_arg(out)?;
        let text = std::str::from_utf8(slice_arg(toml.cast::<u8>(), toml_len, "toml")?)
            .map_err(|_| Failure::invalid("toml: is not UTF-8 text"))?;
        let spec = if network.is_null() {
            SystemFile::from_toml_str(text, Path::new("."))?
        } else {
            let bytes = slice_arg(network, network_len, "network")?;
            let format = text_arg(network_format, "network_format")?;
            let net = match format {
                "onnx" => parse_onnx(bytes, "network")?,
                "json" | "nnet" => {
                    let text =
                        std::str::from_utf8(bytes).map_err(|_| Failure::invalid("network: is not UTF-8 text"))?;
                    if format == "json" {
                        parse_json_network(text, "network")?
                    } else {
                        parse_nnet(text, "network")?
                    }
                }
                other => {
                    return Err(Failure::invalid(format!(
                        "network_format: '{other}' is not a network format (onnx, json, nnet)"
                    )))
                }
            };
            SystemFile::from_parts(text, "system file", net)?
        };
        give(out, bw_system { spec });
        Ok(())
    })
}

/// Releases a system (NULL is ignored). Gains and runtimes built from it stay valid.
#[no_mangle]
pub extern "C" fn bw_system_free(system: *mut bw_system) {
    free_handle(system);
}

/// Designs the gain by the system file's `[design]` section and verifies it (A − L C ≥ 0, a
/// certified spectral radius < 1). May take a while (an SDP or LP solve): a start-up call. On
/// success `*out` is a new gain, to be released with `bw_gain_free`.
#[no_mangle]
pub extern "C" fn bw_gain_design(system: *const bw_system, out: *mut *mut bw_gain) -> bw_status {
    call(|| {
        let out = out_arg(out)?;
        let spec = &system_arg(system)?.spec;
        let gain = design(&spec.model, &spec.design)?;
        give(out, bw_gain { gain });
        Ok(())
    })
}

/// Verifies a given L (`rows` × `cols`, row-major, `rows` = states, `cols` = outputs) for the
/// system: sizes, finite entries, A − L C ≥ 0 up to round-off, a certified spectral radius < 1.
/// For a gain designed earlier (e.g. by `boundwatch design --json`), without the solver at
/// start-up. On success `*out` is a new gain, to be released with `bw_gain_free`.
#[no_mangle]
pub extern "C" fn bw_gain_verify(
    system: *const bw_system,
    l: *const f64,
    rows: usize,
    cols: usize,
    out: *mut *mut bw_gain,
) -> bw_status {
    call(|| {
        let out = out_arg(out)?;
        let spec = &system_arg(system)?.spec;
        let len = rows.checked_mul(cols).ok_or_else(|| Failure::invalid("gain: rows × cols overflows"))?;
        let values = slice_arg(l, len, "l")?;
        let gain = Gain::verify(&spec.model, DMatrix::from_row_slice(rows, cols, values))?;
        give(out, bw_gain { gain });
        Ok(())
    })
}

/// Copies L, row-major, into `l` (`len` ≥ states × outputs entries).
#[no_mangle]
pub extern "C" fn bw_gain_matrix(gain: *const bw_gain, l: *mut f64, len: usize) -> bw_status {
    call(|| {
        let gain = &gain_arg(gain)?.gain;
        let (n, p) = gain.l().shape();
        if len < n * p {
            return Err(Failure::buffer(format!("l: has {len} entries, L needs {} ({n}×{p})", n * p)));
        }
        if n * p > 0 && l.is_null() {
            return Err(Failure::null("l"));
        }
        for i in 0..n {
            for j in 0..p {
                // SAFETY: `l` points to at least n·p writable entries (checked length)
                unsafe { *l.add(i * p + j) = gain.l()[(i, j)] };
            }
        }
        Ok(())
    })
}

/// Fills `*out` with the gain's dimensions and certified figures.
#[no_mangle]
pub extern "C" fn bw_gain_info(gain: *const bw_gain, out: *mut bw_gain_summary) -> bw_status {
    call(|| {
        let gain = &gain_arg(gain)?.gain;
        // SAFETY: checked non-NULL, a writable bw_gain_summary
        let out = unsafe { out.as_mut() }.ok_or_else(|| Failure::null("out"))?;
        *out = bw_gain_summary {
            states: gain.l().nrows(),
            outputs: gain.l().ncols(),
            spectral_radius: gain.spectral_radius(),
            coupled_spectral_radius: gain.coupled_spectral_radius(),
            hinf_gain: gain.hinf_gain(),
            min_ao: gain.min_ao(),
        };
        Ok(())
    })
}

/// Releases a gain (NULL is ignored). Runtimes built with it stay valid.
#[no_mangle]
pub extern "C" fn bw_gain_free(gain: *mut bw_gain) {
    free_handle(gain);
}

pub(crate) fn out_arg<T>(out: *mut *mut T) -> Outcome<*mut *mut T> {
    if out.is_null() {
        return Err(Failure::null("out"));
    }
    Ok(out)
}

pub(crate) fn system_arg<'a>(system: *const bw_system) -> Outcome<&'a bw_system> {
    // SAFETY: NULL or a system from this library, not yet freed
    unsafe { system.as_ref() }.ok_or_else(|| Failure::null("system"))
}

pub(crate) fn gain_arg<'a>(gain: *const bw_gain) -> Outcome<&'a bw_gain> {
    // SAFETY: NULL or a gain from this library, not yet freed
    unsafe { gain.as_ref() }.ok_or_else(|| Failure::null("gain"))
}

/// Drops a boxed handle (NULL ignored); a panic in a destructor is caught.
pub(crate) fn free_handle<T>(handle: *mut T) {
    if handle.is_null() {
        return;
    }
    let _ = call(|| {
        // SAFETY: a handle from Box::into_raw in this library, freed once (the header's contract)
        drop(unsafe { Box::from_raw(handle) });
        Ok(())
    });
}

// the header promises that systems and gains may be shared between threads, and that runtimes and
// rows may move between them
const _: () = {
    const fn shared<T: Send + Sync>() {}
    const fn movable<T: Send>() {}
    shared::<bw_system>();
    shared::<bw_gain>();
    movable::<crate::runtime::bw_runtime>();
    movable::<crate::rows::bw_rows>();
};
