#pragma once
// Errors a user can act on. InputError: the case file is wrong (refused before step 0).
// RunError: the simulation went wrong while running (NaN, particle lost, overlap too large).
#include <stdexcept>
#include <string>

namespace topple {

/// A problem with the user's input, located in a file: "file:line: key = value: what is allowed".
class InputError : public std::runtime_error {
public:
    InputError(std::string file, int line, std::string key, std::string message)
        : std::runtime_error(format(file, line, key, message)),
          file_(std::move(file)), line_(line), key_(std::move(key)) {}
    const std::string& file() const { return file_; }
    int line() const { return line_; }
    const std::string& key() const { return key_; }

private:
    static std::string format(const std::string& file, int line, const std::string& key, const std::string& msg) {
        // Built by append: GCC 12 warns falsely (-Wrestrict) on literal + string chains here.
        std::string s = file;
        if (line > 0) s.append(":").append(std::to_string(line));
        s.append(": ");
        if (!key.empty()) s.append("key '").append(key).append("': ");
        s.append(msg);
        return s;
    }
    std::string file_;
    int line_;
    std::string key_;
};

/// The run cannot go on (diverged, particle left the domain ...). step and particle id name where.
class RunError : public std::runtime_error {
public:
    RunError(long long step, long long particle_id, const std::string& what)
        : std::runtime_error(what), step_(step), particle_id_(particle_id) {}
    long long step() const { return step_; }
    long long particle_id() const { return particle_id_; }

private:
    long long step_;
    long long particle_id_;
};

}  // namespace topple
