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
namespace {

// Writes go out in pieces of this size: large enough that the system calls cost nothing, small enough
// to be nothing beside the state of a run (pages of it that a small file never touches are not resident).
constexpr std::size_t kBufferBytes = std::size_t{256} << 10;

[[noreturn]] void fail(const std::string& what, const std::string& file, int err) {
    throw std::runtime_error("cannot " + what + " " + file + ": " + std::strerror(err));
}

}  // namespace

AtomicFileWriter::AtomicFileWriter(std::string path) : path_(std::move(path)), tmp_(path_ + ".tmp") {
    fd_ = ::open(tmp_.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    if (fd_ < 0) fail("write", tmp_, errno);
}

AtomicFileWriter::~AtomicFileWriter() {
    if (fd_ < 0) return;
    ::close(fd_);
    std::remove(tmp_.c_str());
}

void AtomicFileWriter::write(std::string_view bytes) {
    size_ += bytes.size();
    // The buffer's full size at once: grown by appends it would double past it (twice the memory).
    if (buffer_.capacity() < kBufferBytes) buffer_.reserve(kBufferBytes);
    if (buffer_.size() + bytes.size() <= kBufferBytes) {
        buffer_.append(bytes);
        return;
    }
    flush();
    if (bytes.size() >= kBufferBytes) put(bytes);  // a large block goes out as it is
    else buffer_.append(bytes);
}

void AtomicFileWriter::write_at(std::uint64_t offset, std::string_view bytes) {
    flush();
    std::size_t done = 0;
    while (done < bytes.size()) {
        const ssize_t w = ::pwrite(fd_, bytes.data() + done, bytes.size() - done, static_cast<off_t>(offset + done));
        if (w < 0) {
            if (errno == EINTR) continue;
            fail("write", tmp_, errno);
        }
        done += static_cast<std::size_t>(w);
    }
}

void AtomicFileWriter::flush() {
    put(buffer_);
    buffer_.clear();
}

void AtomicFileWriter::put(std::string_view bytes) {
    std::size_t done = 0;
    while (done < bytes.size()) {
        const ssize_t w = ::write(fd_, bytes.data() + done, bytes.size() - done);
        if (w < 0) {
            if (errno == EINTR) continue;
            fail("write", tmp_, errno);
        }
        done += static_cast<std::size_t>(w);
    }
}

void AtomicFileWriter::commit() {
    flush();
    ::fsync(fd_);
    ::close(fd_);
    fd_ = -1;
    if (std::rename(tmp_.c_str(), path_.c_str()) != 0) {
        const int err = errno;
        std::remove(tmp_.c_str());
        throw std::runtime_error("cannot rename " + tmp_ + " to " + path_ + ": " + std::strerror(err));
    }
}

void write_file_atomic(const std::string& path, std::string_view content) { write_file_atomic(path, {content}); }

void write_file_atomic(const std::string& path, std::initializer_list<std::string_view> parts) {
    AtomicFileWriter file(path);
    for (std::string_view content : parts) file.write(content);
    file.commit();
}

std::string read_file(const std::string& path) {
    std::ifstream in(path, std::ios::binary);
    if (!in) throw std::runtime_error("cannot read " + path);
    std::ostringstream s;
    s << in.rdbuf();
    return s.str();
}

}  // namespace topple::io
