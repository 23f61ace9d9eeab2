#pragma once
// Every output file is written to a temporary name in the same folder and renamed into place, so a
// run killed at any moment never leaves a torn file (DESIGN.md "One run, one directory").
//
// The large outputs (the checkpoint, particles.csv, the snapshots) are streamed through a fixed buffer
// (AtomicFileWriter) rather than built whole in memory first: a file of 630 B per ball held as a string
// while it is written would be most of the process's peak memory (docs/BENCHMARKS.md "Memory").
#include <cstdint>
#include <initializer_list>
#include <string>
#include <string_view>

namespace topple::io {

/// Where a writer puts its bytes: a file being written (AtomicFileWriter) or a string (StringSink).
class ByteSink {
public:
    virtual ~ByteSink() = default;
    virtual void write(std::string_view bytes) = 0;
    /// Writes a trivially copyable value's bytes as the machine holds them.
    template <typename T>
    void write_bytes(const T* data, std::size_t count) {
        write(std::string_view(reinterpret_cast<const char*>(data), count * sizeof(T)));
    }
};

/// The bytes in a string (tests, and writers whose text a caller wants back).
class StringSink final : public ByteSink {
public:
    void write(std::string_view bytes) override { text.append(bytes); }
    std::string text;
};

/// A file written in pieces to `path`.tmp and renamed to `path` by commit() (after fsync). Destroyed
/// without commit() (an exception on the way), it removes the temporary and leaves `path` as it was.
/// Throws std::runtime_error naming the file when the system refuses.
class AtomicFileWriter final : public ByteSink {
public:
    explicit AtomicFileWriter(std::string path);
    ~AtomicFileWriter() override;
    AtomicFileWriter(const AtomicFileWriter&) = delete;
    AtomicFileWriter& operator=(const AtomicFileWriter&) = delete;

    void write(std::string_view bytes) override;
    /// Overwrites bytes already written, from `offset` (a header whose fields are known only at the end).
    void write_at(std::uint64_t offset, std::string_view bytes);
    /// Bytes written so far.
    std::uint64_t size() const { return size_; }
    /// Flushes, fsyncs and renames the file into place.
    void commit();

private:
    void flush();
    void put(std::string_view bytes);
    std::string path_, tmp_;
    int fd_ = -1;
    std::string buffer_;
    std::uint64_t size_ = 0;
};

/// Writes `content` to `path` atomically (temporary file + fsync + rename). Throws std::runtime_error.
void write_file_atomic(const std::string& path, std::string_view content);
/// The same, for content in several parts (written one after the other, never joined in memory).
void write_file_atomic(const std::string& path, std::initializer_list<std::string_view> parts);

/// Reads a whole file; throws std::runtime_error naming the file if it cannot.
std::string read_file(const std::string& path);

}  // namespace topple::io
