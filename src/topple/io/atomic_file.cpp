#include "topple/io/atomic_file.h"

#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <sstream>
#include <stdexcept>

namespace topple::io {

void write_file_atomic(const std::string& path, std::string_view content) { write_file_atomic(path, {content}); }

void write_file_atomic(const std::string& path, std::initializer_list<std::string_view> parts) {
    const std::string tmp = path + ".tmp";
    const int fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    if (fd < 0) throw std::runtime_error("cannot write " + tmp + ": " + std::strerror(errno));
    for (std::string_view content : parts) {
        std::size_t done = 0;
        while (done < content.size()) {
            const ssize_t w = ::write(fd, content.data() + done, content.size() - done);
            if (w < 0) {
                if (errno == EINTR) continue;
                const int err = errno;
                ::close(fd);
                throw std::runtime_error("cannot write " + tmp + ": " + std::strerror(err));
            }
            done += static_cast<std::size_t>(w);
        }
    }
    ::fsync(fd);
    ::close(fd);
    if (std::rename(tmp.c_str(), path.c_str()) != 0)
        throw std::runtime_error("cannot rename " + tmp + " to " + path + ": " + std::strerror(errno));
}

std::string read_file(const std::string& path) {
    std::ifstream in(path, std::ios::binary);
    if (!in) throw std::runtime_error("cannot read " + path);
    std::ostringstream s;
    s << in.rdbuf();
    return s.str();
}

}  // namespace topple::io
