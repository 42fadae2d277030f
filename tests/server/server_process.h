// A real viabd for the tests: fork/exec on a free loopback port (--listen 127.0.0.1:0,
// --port-file), killed with any signal, restarted on the same store.
#ifndef VIAB_TESTS_SERVER_SERVER_PROCESS_H_
#define VIAB_TESTS_SERVER_SERVER_PROCESS_H_

#include <fcntl.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

namespace viab::testing {

class ServerProcess {
 public:
  ServerProcess(std::string store, std::vector<std::string> args)
      : store_(std::move(store)), args_(std::move(args)) {}
  ~ServerProcess() { Kill(SIGKILL); }

  // Starts viabd and waits until it listens; false (and the log on stderr) otherwise.
  bool Start() {
    // Inside the store as dot files (which the store ignores), so removing the store cleans up.
    const std::string port_file = store_ + "/.viabd.port";
    log_ = store_ + "/.viabd.log";
    std::filesystem::remove(port_file);
    std::vector<std::string> argv = {VIABD_PATH, "--store",     store_,   "--listen",
                                     listen_,    "--port-file", port_file};
    argv.insert(argv.end(), args_.begin(), args_.end());
    pid_ = fork();
    if (pid_ == 0) {
      const int fd = open(log_.c_str(), O_WRONLY | O_CREAT | O_APPEND, 0644);
      dup2(fd, 1);
      dup2(fd, 2);
      std::vector<char*> c;
      for (std::string& a : argv) c.push_back(a.data());
      c.push_back(nullptr);
      execv(c[0], c.data());
      _exit(127);
    }
    for (int i = 0; i < 200; ++i) {
      std::ifstream in(port_file);
      if (in >> port_ && port_ > 0) return true;
      int status;
      if (waitpid(pid_, &status, WNOHANG) == pid_) break;
      std::this_thread::sleep_for(std::chrono::milliseconds(50));
    }
    pid_ = -1;
    return false;
  }

  // Sends the signal and waits for the process; returns its exit status (-signal if killed).
  int Kill(int sig) {
    if (pid_ <= 0) return 0;
    ::kill(pid_, sig);
    int status = 0;
    waitpid(pid_, &status, 0);
    pid_ = -1;
    return WIFEXITED(status) ? WEXITSTATUS(status) : -WTERMSIG(status);
  }

  // The next Start listens here (a restart on the same port, for clients that stay
  // connected); 127.0.0.1:0 (any free port) by default.
  void set_listen(std::string listen) { listen_ = std::move(listen); }
  int port() const { return port_; }
  pid_t pid() const { return pid_; }

  std::string target() const { return "127.0.0.1:" + std::to_string(port_); }
  std::string Log() const {
    std::ifstream in(log_);
    std::stringstream ss;
    ss << in.rdbuf();
    return ss.str();
  }

 private:
  std::string store_;
  std::vector<std::string> args_;
  std::string log_;
  std::string listen_ = "127.0.0.1:0";
  pid_t pid_ = -1;
  int port_ = 0;
};

inline std::string TempDir(const std::string& tag) {
  std::string tmpl =
      (std::filesystem::temp_directory_path() / ("viab-" + tag + "-XXXXXX")).string();
  return mkdtemp(tmpl.data());
}

inline std::string ReadFile(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

}  // namespace viab::testing

#endif  // VIAB_TESTS_SERVER_SERVER_PROCESS_H_
