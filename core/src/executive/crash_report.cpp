#include "mppi/crash_report.hpp"

#include <fcntl.h>
#include <signal.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <mutex>

#include "mppi/executive.hpp"

namespace mppi {
namespace crash {
namespace {

// Static TLS: the handler reads the crashing thread's slot.
__attribute__((tls_model("initial-exec"))) thread_local Slot t_slot;
// The thread's alternate signal stack, released when the thread ends (after
// the stack is switched off).
struct AltStack {
  void* mem = nullptr;
  ~AltStack() {
    if (!mem) return;
    stack_t st{};
    st.ss_flags = SS_DISABLE;
    ::sigaltstack(&st, nullptr);
    std::free(mem);
  }
};
thread_local AltStack t_stack;

constexpr int kSignals[] = {SIGSEGV, SIGBUS, SIGFPE, SIGILL, SIGABRT};
constexpr std::size_t kStackSize = 64 * 1024;
constexpr int kMaxFds = 8;

std::atomic<bool> g_installed{false};
char g_program[64] = "mppi";
std::atomic<int> g_fds[kMaxFds] = {{-1}, {-1}, {-1}, {-1}, {-1}, {-1}, {-1}, {-1}};

// The crash summary, prepared before the run: paths and the text around the
// crash's fields. The handler reads whichever buffer g_summary points at.
struct Summary {
  std::string path, tmp, head, tail;
};
std::mutex g_summary_mu;  // preparing only, never in the handler
Summary g_summaries[2];
std::atomic<const Summary*> g_summary{nullptr};
int g_next_summary = 0;

const char* signal_name(int sig) {
  switch (sig) {
    case SIGSEGV: return "SIGSEGV";
    case SIGBUS: return "SIGBUS";
    case SIGFPE: return "SIGFPE";
    case SIGILL: return "SIGILL";
    case SIGABRT: return "SIGABRT";
  }
  return "signal";
}

// ---- async-signal-safe output into a fixed buffer
struct Out {
  char buf[4096];
  std::size_t n = 0;
  void put(const char* s) {
    if (!s) return;
    while (*s && n < sizeof(buf)) buf[n++] = *s++;
  }
  void put_json(const char* s) {  // the contents of a JSON string
    static const char hex[] = "0123456789abcdef";
    if (!s) return;
    for (; *s && n + 6 < sizeof(buf); ++s) {
      const unsigned char c = static_cast<unsigned char>(*s);
      if (c == '"' || c == '\\') { buf[n++] = '\\'; buf[n++] = static_cast<char>(c); }
      else if (c < 0x20) { put("\\u00"); buf[n++] = hex[c >> 4]; buf[n++] = hex[c & 15]; }
      else buf[n++] = static_cast<char>(c);
    }
  }
};

void write_all(int fd, const char* p, std::size_t n) {
  while (n > 0) {
    const ssize_t w = ::write(fd, p, n);
    if (w < 0) {
      if (errno == EINTR) continue;
      return;
    }
    p += w;
    n -= static_cast<std::size_t>(w);
  }
}

extern "C" void mppi_crash_handler(int sig, siginfo_t*, void*) {
  const int saved = errno;
  const Slot s = t_slot;
  Out line;
  line.put(g_program);
  line.put(": crashed: ");
  line.put(signal_name(sig));
  if (s.instance) {
    line.put(" in plugin instance '");
    line.put(s.instance);
    line.put("', method ");
    line.put(s.method ? s.method : "?");
  } else {
    line.put(" outside any plugin call");
  }
  line.put("; exit code 7 (docs/robustness.md)\n");
  write_all(2, line.buf, line.n);

  for (auto& f : g_fds) {
    const int fd = f.load(std::memory_order_relaxed);
    if (fd >= 0) ::fsync(fd);
  }

  if (const Summary* sum = g_summary.load(std::memory_order_acquire)) {
    const int fd = ::open(sum->tmp.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
    if (fd >= 0) {
      write_all(fd, sum->head.data(), sum->head.size());
      Out j;
      j.put("  \"stop_reason\": \"crashed: ");
      j.put(signal_name(sig));
      if (s.instance) {
        j.put(" in ");
        j.put_json(s.instance);
        j.put(" (");
        j.put_json(s.method);
        j.put(")");
      }
      j.put("\",\n  \"crash\": {\"signal\": \"");
      j.put(signal_name(sig));
      j.put("\", \"instance\": ");
      if (s.instance) { j.put("\""); j.put_json(s.instance); j.put("\""); } else { j.put("null"); }
      j.put(", \"method\": ");
      if (s.method) { j.put("\""); j.put_json(s.method); j.put("\""); } else { j.put("null"); }
      j.put("},\n");
      write_all(fd, j.buf, j.n);
      write_all(fd, sum->tail.data(), sum->tail.size());
      ::fsync(fd);
      ::close(fd);
      ::rename(sum->tmp.c_str(), sum->path.c_str());
    }
  }
  errno = saved;
  ::_exit(exit_code::kCrashed);
}

void give_thread_stack() {
  if (t_stack.mem) return;
  void* mem = std::malloc(kStackSize);  // once per thread, before any crash
  if (!mem) return;
  stack_t st{};
  st.ss_sp = mem;
  st.ss_size = kStackSize;
  st.ss_flags = 0;
  if (::sigaltstack(&st, nullptr) == 0) t_stack.mem = mem;
  else std::free(mem);
}

}  // namespace

Slot& slot() { return t_slot; }

bool installed() { return g_installed.load(); }

bool install(const char* program, std::string* error) {
  give_thread_stack();
  if (g_installed.exchange(true)) return true;
  std::snprintf(g_program, sizeof(g_program), "%s", program ? program : "mppi");
  struct sigaction sa {};
  sa.sa_sigaction = mppi_crash_handler;
  sa.sa_flags = SA_SIGINFO | SA_ONSTACK | SA_RESETHAND;
  sigemptyset(&sa.sa_mask);
  for (int sig : kSignals) {
    if (::sigaction(sig, &sa, nullptr) != 0) {
      if (error) *error = std::string("sigaction: ") + std::strerror(errno);
      return false;
    }
  }
  return true;
}

void thread_started() {
  if (g_installed.load()) give_thread_stack();
}

void prepare_summary(const std::string& path, const std::string& config_json) {
  std::lock_guard<std::mutex> lk(g_summary_mu);
  if (path.empty()) {
    g_summary.store(nullptr, std::memory_order_release);
    return;
  }
  // Two buffers: the one the handler may be reading is never rewritten.
  Summary& s = g_summaries[g_next_summary];
  g_next_summary ^= 1;
  s.path = path;
  s.tmp = path + ".tmp";
  s.head = "{\n  \"status\": \"crashed\",\n  \"ok\": false,\n";
  s.tail = "  \"error\": \"the process died of a fatal signal (see the crash line on stderr)\",\n  \"config\": " +
           (config_json.empty() ? std::string("{}") : config_json) + "\n}\n";
  g_summary.store(&s, std::memory_order_release);
}

void add_fd(int fd) {
  for (auto& f : g_fds) {
    int expected = -1;
    if (f.compare_exchange_strong(expected, fd)) return;
  }
}

void remove_fd(int fd) {
  for (auto& f : g_fds) {
    int expected = fd;
    if (f.compare_exchange_strong(expected, -1)) return;
  }
}

}  // namespace crash
}  // namespace mppi
