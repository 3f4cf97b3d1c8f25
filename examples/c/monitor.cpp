// monitor_cpp SYSTEM_FILE CSV [--network PATH]: examples/c/monitor.c over the C++ wrapper
// (boundwatch.hpp); the same JSON lines as `boundwatch monitor`.
#include "boundwatch.hpp"

#include <cstdio>
#include <fstream>
#include <iostream>
#include <string>

int main(int argc, char **argv) {
    std::string system_path, csv_path, network_path;
    for (int i = 1; i < argc; i++) {
        std::string arg = argv[i];
        if (arg == "--network" && i + 1 < argc) {
            network_path = argv[++i];
        } else if (system_path.empty()) {
            system_path = arg;
        } else {
            csv_path = arg;
        }
    }
    if (system_path.empty() || csv_path.empty()) {
        std::cerr << "usage: " << argv[0] << " SYSTEM_FILE CSV [--network PATH]\n";
        return 2;
    }
    try {
        boundwatch::System system(system_path, network_path);
        boundwatch::Runtime runtime(system, boundwatch::Gain::design(system));
        boundwatch::Rows rows(runtime);
        std::ifstream input(csv_path, std::ios::binary);
        if (!input) {
            std::cerr << "error: " << csv_path << ": cannot be opened\n";
            return 2;
        }
        std::string line;
        unsigned long long records = 0, errors = 0;
        while (std::getline(input, line)) {
            bw_row row;
            try {
                row = rows.line(line);
            } catch (const boundwatch::Error &e) {
                std::cout.flush();
                std::cerr << "error: " << csv_path << ", " << e.what() << "\n";
                return 2;
            }
            if (row.kind == BW_LINE_DATA) {
                if (runtime.try_update(row.t, row.y, row.u, row.candidate) == BW_OK) {
                    std::cout << runtime.json({row.t_text, row.t_len});
                    records++;
                    continue;
                }
                runtime.skip(row.t);
                std::cout << boundwatch::error_json(row.line, runtime.error());
                errors++;
            } else if (row.kind == BW_LINE_REJECTED) {
                if (row.has_t) {
                    runtime.skip(row.t);
                }
                std::cout << boundwatch::error_json(row.line, row.problem);
                errors++;
            }
        }
        std::cout.flush();
        std::cerr << records << " records, " << errors << " rows rejected\n";
    } catch (const boundwatch::Error &e) {
        std::cerr << "error: " << e.what() << "\n";
        return 2;
    }
    return 0;
}
