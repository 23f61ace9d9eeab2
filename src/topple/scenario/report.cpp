#include "topple/scenario/report.h"

#include <cstdio>
#include <cstdlib>
#include <filesystem>

#include <fmt/format.h>

#ifndef TOPPLE_SOURCE_DIR
#define TOPPLE_SOURCE_DIR "."
#endif

namespace topple::scenario {

int write_reports(const std::vector<std::string>& folders, const std::string& study) {
    namespace fs = std::filesystem;
    const std::string script = std::string(TOPPLE_SOURCE_DIR) + "/tools/report/report.py";
    if (!fs::exists(script)) {
        std::fprintf(stderr, "error: the report script %s is not there\n", script.c_str());
        return 2;
    }
    // Debian's interpreter first, as for the plots (scenario/run.cpp).
    const std::string python = fs::exists("/usr/bin/python3") ? "/usr/bin/python3" : "python3";
    std::string cmd = fmt::format("'{}' '{}'", python, script);
    for (const std::string& f : folders) {
        if (f.find('\'') != std::string::npos) {
            std::fprintf(stderr, "error: a folder name with a quote is not supported: %s\n", f.c_str());
            return 2;
        }
        cmd += fmt::format(" '{}'", f);
    }
    const int rc = std::system(cmd.c_str());
    if (rc != 0) return 2;
    if (study.empty()) return 0;
    if (study.find('\'') != std::string::npos) {
        std::fprintf(stderr, "error: a folder name with a quote is not supported: %s\n", study.c_str());
        return 2;
    }
    std::string study_cmd = fmt::format("'{}' '{}' --study '{}'", python, script, study);
    for (const std::string& f : folders) study_cmd += fmt::format(" '{}'", f);
    return std::system(study_cmd.c_str()) == 0 ? 0 : 2;
}

}  // namespace topple::scenario
