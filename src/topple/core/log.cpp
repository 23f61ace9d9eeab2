#include "topple/core/log.h"

namespace topple {

Log::~Log() {
    if (file_) std::fclose(file_);
}

void Log::open(const std::string& path) {
    if (file_) std::fclose(file_);
    file_ = std::fopen(path.c_str(), "a");
}

void Log::line(const std::string& text) {
    std::fputs(text.c_str(), stdout);
    std::fputc('\n', stdout);
    std::fflush(stdout);
    if (file_) {
        std::fputs(text.c_str(), file_);
        std::fputc('\n', file_);
        std::fflush(file_);
    }
}

}  // namespace topple
