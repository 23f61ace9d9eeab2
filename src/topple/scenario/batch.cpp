#include "topple/scenario/batch.h"

#include <fcntl.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <csignal>
#include <cstdio>
#include <filesystem>
#include <thread>

#include "topple/core/signals.h"

extern char** environ;

namespace topple::scenario {
namespace fs = std::filesystem;
namespace {

std::string self_executable() {
    std::error_code ec;
    const fs::path p = fs::read_symlink("/proc/self/exe", ec);
    return ec ? std::string("topple") : p.string();
}

/// Starts `args` (args[0] the program) with stdout and stderr into `log`; returns the pid (-1 on failure).
pid_t spawn(const std::vector<std::string>& args, const std::string& log) {
    posix_spawn_file_actions_t actions;
    posix_spawn_file_actions_init(&actions);
    posix_spawn_file_actions_addopen(&actions, STDOUT_FILENO, log.c_str(), O_WRONLY | O_CREAT | O_APPEND, 0644);
    posix_spawn_file_actions_adddup2(&actions, STDOUT_FILENO, STDERR_FILENO);
    std::vector<char*> argv;
    for (const std::string& a : args) argv.push_back(const_cast<char*>(a.c_str()));
    argv.push_back(nullptr);
    pid_t pid = -1;
    const int rc = posix_spawn(&pid, argv[0], &actions, nullptr, argv.data(), environ);
    posix_spawn_file_actions_destroy(&actions);
    return rc == 0 ? pid : -1;
}

}  // namespace

bool run_resumable(const std::string& dir) { return fs::exists(dir + "/checkpoint/checkpoint.bin"); }

BatchResult run_batch(const std::vector<BatchRun>& runs, const BatchOptions& o) {
    const std::string exe = o.executable.empty() ? self_executable() : o.executable;
    const int jobs = std::max(1, o.jobs);
    install_stop_handlers();
    BatchResult result;
    std::map<pid_t, std::size_t> running;  // pid -> run
    std::map<std::size_t, std::chrono::steady_clock::time_point> started;
    std::size_t next = 0;
    // Stopping, the runs not started stay undone: wait only for the running ones (they checkpoint and stop).
    while ((!result.interrupted && next < runs.size()) || !running.empty()) {
        if (!result.interrupted && stop_requested() != 0) {
            // Each running child checkpoints and stops (the signal may have reached them already).
            result.interrupted = true;
            for (const auto& [pid, k] : running) kill(pid, SIGTERM);
        }
        while (!result.interrupted && static_cast<int>(running.size()) < jobs && next < runs.size()) {
            const std::size_t k = next++;
            const BatchRun& r = runs[k];
            std::vector<std::string> args;
            if (run_resumable(r.dir)) {
                args = {exe, "resume", r.dir, "--quiet"};
            } else {
                args = {exe, "run", r.case_file, "--out", r.dir, "--force", "--quiet"};
                if (!o.packing_cache.empty()) args.insert(args.end(), {"--packing-cache", o.packing_cache});
                for (const std::string& s : r.sets) args.insert(args.end(), {"--set", s});
            }
            if (o.threads > 0) args.insert(args.end(), {"--threads", std::to_string(o.threads)});
            fs::create_directories(fs::path(r.log).parent_path());
            const pid_t pid = spawn(args, r.log);
            if (pid < 0) {
                std::fprintf(stderr, "error: cannot start %s\n", exe.c_str());
                result.exit_codes[k] = 1;
                if (o.on_end) o.on_end(k, 1, 0.0);
                continue;
            }
            running[pid] = k;
            started[k] = std::chrono::steady_clock::now();
            if (o.on_start) o.on_start(k, args);
        }
        int status = 0;
        const pid_t pid = waitpid(-1, &status, WNOHANG);
        if (pid <= 0) {
            std::this_thread::sleep_for(std::chrono::milliseconds(200));
            continue;
        }
        const auto it = running.find(pid);
        if (it == running.end()) continue;
        const std::size_t k = it->second;
        running.erase(it);
        const int code = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
        result.exit_codes[k] = code;
        if (o.on_end)
            o.on_end(k, code, std::chrono::duration<double>(std::chrono::steady_clock::now() - started[k]).count());
    }
    return result;
}

}  // namespace topple::scenario
