#pragma once
// The run's log: each line to stdout and to RUN_DIR/log.txt.
#include <cstdio>
#include <string>

#include <fmt/format.h>

namespace topple {

class Log {
public:
    Log() = default;
    ~Log();
    Log(const Log&) = delete;
    Log& operator=(const Log&) = delete;
    /// Opens (appends to) the log file.
    void open(const std::string& path);
    void line(const std::string& text);
    template <typename... Args>
    void info(fmt::format_string<Args...> f, Args&&... args) {
        line(fmt::format(f, std::forward<Args>(args)...));
    }

private:
    std::FILE* file_ = nullptr;
};

}  // namespace topple
