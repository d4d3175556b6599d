// mppi/crash_report.hpp - the crash reporter: what a process prints and
// leaves behind when a plugin (or anything else) dies of SIGSEGV, SIGBUS,
// SIGFPE, SIGILL or SIGABRT.
//
// The executive and the optimizer record, before each call into a plugin, the
// instance and the method in a per-thread slot (CallScope: pointer stores to
// strings that outlive the call, no allocation, no lock). The handler, which
// install() sets with sigaction(SA_ONSTACK) on an alternate signal stack
// allocated at install time, uses only async-signal-safe calls (write, open,
// fsync, rename, _exit) and preallocated text:
//   1. one line on stderr:
//        mppi: crashed: SIGSEGV in plugin instance 'costs.boom', method Cost::running_cost
//   2. fsync() of the registered descriptors (the run's timing.csv),
//   3. <run folder>/summary.json from the text prepared by prepare_summary()
//      ("status": "crashed", "ok": false, the crash's signal, instance and
//      method, the effective configuration),
//   4. _exit(exit_code::kCrashed) (7; docs/robustness.md, "Exit codes").
#pragma once

#include <string>

namespace mppi {
namespace crash {

/// What a thread is calling. Null members: not inside a plugin call.
struct Slot {
  const char* instance = nullptr;  ///< the instance name (Plugin::instance_name()), e.g. "costs.goal"
  const char* method = nullptr;    ///< a string literal, e.g. "Cost::running_cost"
};

/// The calling thread's slot (static TLS: readable from the signal handler).
Slot& slot();

/// Records `instance` and `method` for the scope's lifetime and restores the
/// enclosing call's record after it (nested calls, decorators).
class CallScope {
 public:
  CallScope(const std::string& instance, const char* method) : s_(slot()), prev_(s_) {
    s_.instance = instance.c_str();
    s_.method = method;
  }
  ~CallScope() { s_ = prev_; }
  CallScope(const CallScope&) = delete;
  CallScope& operator=(const CallScope&) = delete;

 private:
  Slot& s_;
  Slot prev_;
};

/// Installs the handlers (once per process; later calls only give the calling
/// thread its own alternate stack). `program` prefixes the crash line.
bool install(const char* program, std::string* error);
/// Gives the calling thread an alternate signal stack (a worker thread that
/// may run plugin code; a no-op unless install() ran).
void thread_started();
/// Whether install() ran in this process.
bool installed();

/// Prepares the crash summary of a run: written to `path` (through
/// `path`.tmp and rename) with `config_json` as its "config". Empty `path`:
/// no summary. Not async-signal-safe (call before the run).
void prepare_summary(const std::string& path, const std::string& config_json);
/// Descriptors fsync'ed by the handler (at most 8; -1 frees the entry).
void add_fd(int fd);
void remove_fd(int fd);

}  // namespace crash
}  // namespace mppi
