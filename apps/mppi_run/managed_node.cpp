// managed_node.cpp - see managed_node.hpp.
#include "managed_node.hpp"

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <csignal>
#include <filesystem>
#include <map>
#include <memory>
#include <mutex>
#include <stdexcept>

#include <fmt/format.h>

#include "mppi/dds/participant.hpp"
#include "mppi/dds/ros2_lifecycle.hpp"
#include "mppi/dds/service.hpp"
#include "mppi/registry.hpp"
#include "mppi/interruptible_sleep.hpp"

namespace fs = std::filesystem;

namespace mppi_run {

namespace {

/// The node's identity and lifecycle settings: the dds transport's parameters as the YAML sets them.
struct NodeSettings {
  bool managed = false;
  mppi::dds::NodeOptions node;
  mppi::dds::Lifecycle::BondOptions bond;
  int service_queue = 64;
  /// The registry that loaded the dds transport's library, kept for the node's life: the process's
  /// participant keeps the type supports the transport registered (their code is in that library)
  /// after each pipeline, and its own registry, goes.
  std::shared_ptr<mppi::Registry> keep;
  std::shared_ptr<mppi::Plugin> keep_plugin;  // holds the library (the registry keeps weak references)
};

bool read_settings(const mppi::PipelineConfig& cfg, bool use_build_tree, NodeSettings* s, std::string* error) {
  s->managed = false;
  if (!cfg.transport.present || cfg.transport.plugin != "dds") return true;
  mppi::RegistryOptions ro;
  ro.plugin_paths = cfg.plugin_paths;
  ro.use_build_tree = use_build_tree;
  s->keep = std::make_shared<mppi::Registry>(ro);
  mppi::Registry& registry = *s->keep;
  std::shared_ptr<mppi::Plugin> plugin = registry.create("dds", mppi::PluginKind::kTransport, error);
  if (!plugin) return false;
  s->keep_plugin = plugin;
  mppi::ParameterDeclarer declared;
  plugin->declare_parameters(declared);
  mppi::apply_parameters(cfg.transport, declared);  // ConfigError with file:line:col
  auto value = [&](const char* name) -> const mppi::ParamValue& {
    for (const auto& spec : declared.specs())
      if (spec->name == name) return spec->current;
    throw std::runtime_error(fmt::format("transport plugin 'dds' declares no parameter '{}'", name));
  };
  auto flag = [&](const char* n) { return std::get<bool>(value(n)); };
  auto text = [&](const char* n) { return std::get<std::string>(value(n)); };
  auto path = [&](const char* n) {
    std::string p = text(n);
    if (!p.empty() && fs::path(p).is_relative() && !cfg.dir.empty()) p = (fs::path(cfg.dir) / p).string();
    return p;
  };
  s->managed = flag("lifecycle");
  mppi::dds::NodeOptions& o = s->node;
  o.shared_participant = true;  // the one the transport of every pipeline attaches to
  o.domain_id = static_cast<int>(std::get<std::int64_t>(value("domain_id")));
  o.node_name = text("node_name");
  o.node_namespace = text("namespace");
  o.loopback_only = flag("loopback_only");
  o.shared_memory = flag("shared_memory");
  o.interfaces = std::get<std::vector<std::string>>(value("interfaces"));
  o.peers = std::get<std::vector<std::string>>(value("peers"));
  o.multicast = flag("multicast");
  o.profile_file = path("profile_file");
  o.security.enabled = flag("security");
  o.security.identity_ca = path("security_identity_ca");
  o.security.identity_certificate = path("security_certificate");
  o.security.private_key = path("security_private_key");
  o.security.permissions_ca = path("security_permissions_ca");
  o.security.governance = path("security_governance");
  o.security.permissions = path("security_permissions");
  s->bond.heartbeat_period = std::get<double>(value("bond_heartbeat_period"));
  s->bond.heartbeat_timeout = std::get<double>(value("bond_heartbeat_timeout"));
  s->service_queue = static_cast<int>(std::get<std::int64_t>(value("service_queue")));
  return true;
}

std::atomic<bool> g_signal{false};
extern "C" void managed_on_signal(int) {
  g_signal.store(true);
  mppi::set_stop_requested(true);
}

std::string value_text(const mppi::ParamValue& v) {
  return std::visit(
      [](const auto& x) -> std::string {
        using T = std::decay_t<decltype(x)>;
        if constexpr (std::is_same_v<T, bool>) return x ? "true" : "false";
        else if constexpr (std::is_same_v<T, std::int64_t> || std::is_same_v<T, double>) return fmt::format("{}", x);
        else if constexpr (std::is_same_v<T, std::string>) return "'" + x + "'";
        else return "[...]";
      },
      v);
}

class ManagedNode {
 public:
  ManagedNode(const ManagedNodeOptions& o, const NodeSettings& s)
      : o_(o), s_(s), log_(o.executive.quiet ? mppi::Logger::Level::kWarn : mppi::Logger::Level::kInfo) {
    o_.executive.handle_signals = true;
  }

  int serve() {
    std::string err;
    node_ = mppi::dds::Node::create(s_.node, &err);
    if (!node_) {
      log_.error(fmt::format("{}: transport: {}", o_.config, err));
      return mppi::exit_code::kBuild;
    }
    host_ = std::make_unique<mppi::dds::ServiceHost>(node_.get());
    mppi::dds::Lifecycle::Hooks hooks;
    hooks.configure = [this](std::string* why) { return configure(why); };
    hooks.activate = [this](std::string*) {
      std::lock_guard<std::mutex> lk(mu_);
      if (ended_)  // the loop failed between configure and activate: an error, not a refusal
        throw std::runtime_error("the control loop has ended (" + last_reason_ + ")");
      log_.info(name() + ": active: commanding");
      return true;
    };
    hooks.deactivate = [this](std::string*) {
      log_.info(name() + ": inactive: not commanding");
      return true;
    };
    hooks.cleanup = [this](std::string*) {
      end_run("lifecycle cleanup");
      log_.info(name() + ": cleaned up: unconfigured (the pipeline is destroyed)");
      return true;
    };
    hooks.shutdown = [this](std::string*) {
      end_run("lifecycle shutdown");
      std::lock_guard<std::mutex> lk(mu_);
      quit_ = true;
      cv_.notify_all();
      return true;
    };
    hooks.error = [this](std::string*) {
      end_run("lifecycle error");
      log_.info(name() + ": error processed: unconfigured (the pipeline is destroyed)");
      return true;
    };
    lc_ = std::make_unique<mppi::dds::Lifecycle>(hooks, s_.bond);
    if (!lc_->attach(host_.get(), &err)) {
      log_.error(fmt::format("{}: lifecycle services: {}", o_.config, err));
      return mppi::exit_code::kBuild;
    }
    managed_.lifecycle = lc_.get();
    managed_.end_run = [this](std::string* reason) {
      if (!end_.load(std::memory_order_acquire)) return false;
      *reason = end_reason_;
      return true;
    };
    const std::string key =
        mppi::dds::managed_node_key(s_.node.domain_id, s_.node.node_namespace, s_.node.node_name);
    mppi::dds::set_managed_node(key, &managed_);
    if (!node_->announce(&err)) log_.warn(name() + ": " + err);
    auto old_int = std::signal(SIGINT, managed_on_signal);
    auto old_term = std::signal(SIGTERM, managed_on_signal);
    host_->start();
    log_.info(name() + ": unconfigured; configure builds the pipeline from " + o_.config);
    int rc = loop();
    host_->stop();
    end_run("signal");  // a signal while configured: the run ended, the pipeline goes
    mppi::dds::set_managed_node(key, nullptr);
    std::signal(SIGINT, old_int == SIG_ERR ? SIG_DFL : old_int);
    std::signal(SIGTERM, old_term == SIG_ERR ? SIG_DFL : old_term);
    lc_.reset();
    host_.reset();
    node_.reset();
    return rc;
  }

 private:
  std::string name() const {
    std::string full = mppi::dds::ros_name(s_.node.node_namespace, s_.node.node_name, "~/x");  // "/ns/node/x"
    full.resize(full.size() - 2);
    return full;
  }

  /// The main thread: runs each configured pipeline's loop.
  int loop() {
    for (;;) {
      std::unique_lock<std::mutex> lk(mu_);
      cv_.wait_for(lk, std::chrono::milliseconds(50), [&] { return pending_ || quit_ || g_signal.load(); });
      if (g_signal.load()) return mppi::exit_code::kStopped;
      if (quit_ && !pending_ && !running_) return mppi::exit_code::kOk;
      if (!pending_) continue;
      pending_ = false;
      running_ = true;
      mppi::Executive* e = exec_.get();
      const std::uint64_t generation = generation_;
      lk.unlock();
      const mppi::RunResult r = e->run();
      lk.lock();
      running_ = false;
      ended_ = true;
      last_reason_ = r.stop_reason;
      const bool requested = end_.load();
      cv_.notify_all();
      lk.unlock();
      log_.info(fmt::format("{}: the control loop ended: {} (status {})", name(), r.stop_reason,
                            mppi::run_status_name(r.status)));
      // SIGINT/SIGTERM during the run reach the executive's handlers: the run ends "stopped".
      if (g_signal.load() || r.status == mppi::RunStatus::kStopped) return mppi::exit_code::kStopped;
      if (!requested)  // the loop's own end is the node's error: errorprocessing, on_error (the host's thread)
        host_->post([this, generation, reason = r.stop_reason] {
          {
            std::lock_guard<std::mutex> g(mu_);
            if (generation != generation_ || !exec_) return;  // cleaned up meanwhile
          }
          log_.error(fmt::format("{}: error: the control loop ended ({}); errorprocessing", name(), reason));
          lc_->raise_error("the control loop ended: " + reason);
        });
    }
  }

  /// configure (the host's thread): the YAML as it is on disk now, the pipeline, the loop.
  bool configure(std::string* why) {
    mppi::PipelineConfig cfg;
    try {
      cfg = mppi::load_pipeline(o_.config, o_.sets);
    } catch (const mppi::ConfigError& e) {
      *why = e.what();
    } catch (const std::exception& e) {
      *why = o_.config + ": " + e.what();
    }
    std::string err;
    if (why->empty()) {
      end_.store(false);
      auto e = mppi::Executive::create(cfg, o_.executive, &err);
      if (!e) {
        *why = err.rfind(cfg.file, 0) == 0 || err.rfind(o_.config, 0) == 0 ? err : o_.config + ": " + err;
      } else {
        loaded_.clear();
        for (const auto& p : e->parameters().entries()) loaded_[p.name] = p.spec->current;
        o_.executive.observers.clear();  // the recorder and the live server see the first pipeline only
        std::lock_guard<std::mutex> lk(mu_);
        exec_ = std::move(e);
        pending_ = true;
        ended_ = false;
        ++generation_;
        cv_.notify_all();
      }
    }
    if (!why->empty()) {
      log_.error(*why);
      return false;
    }
    log_.info(name() + ": configured: pipeline built from " + o_.config + " (inactive: not commanding)");
    return true;
  }

  /// Ends the configured pipeline's loop (if any) with `reason` and destroys the pipeline (the host's thread).
  void end_run(const char* reason) {
    std::unique_ptr<mppi::Executive> e;
    {
      std::unique_lock<std::mutex> lk(mu_);
      if (!exec_) return;
      end_reason_ = reason;
      end_.store(true, std::memory_order_release);
      if (pending_) {  // the main thread had not started it
        pending_ = false;
        ended_ = true;
      }
      cv_.wait(lk, [&] { return !running_; });
      e = std::move(exec_);
    }
    std::string changed;
    for (const auto& p : e->parameters().entries()) {
      auto it = loaded_.find(p.name);
      if (it != loaded_.end() && !(it->second == p.spec->current))
        changed += fmt::format("{}{} = {}", changed.empty() ? "" : ", ", p.name, value_text(p.spec->current));
    }
    if (!changed.empty())
      log_.warn(name() + ": parameters set through the parameter services are not kept (" + changed +
                "); the next configure builds from " + o_.config);
    e.reset();
  }

  ManagedNodeOptions o_;
  NodeSettings s_;
  mppi::StderrLogger log_;
  std::unique_ptr<mppi::dds::Node> node_;
  std::unique_ptr<mppi::dds::ServiceHost> host_;
  std::unique_ptr<mppi::dds::Lifecycle> lc_;
  mppi::dds::ManagedNode managed_;

  std::mutex mu_;
  std::condition_variable cv_;
  std::unique_ptr<mppi::Executive> exec_;  // the configured pipeline
  bool pending_ = false;   // configured, its loop not started yet
  bool running_ = false;   // the main thread is in its run()
  bool ended_ = true;      // its loop ended
  bool quit_ = false;      // shutdown
  std::uint64_t generation_ = 0;
  std::string last_reason_;
  std::atomic<bool> end_{false};
  std::string end_reason_;  // written before end_ is raised
  std::map<std::string, mppi::ParamValue> loaded_;  // the values the pipeline was built with
};

}  // namespace

bool is_managed_node(const mppi::PipelineConfig& cfg, bool use_build_tree, std::string* error) {
  NodeSettings s;
  if (!read_settings(cfg, use_build_tree, &s, error)) return false;
  return s.managed;
}

int run_managed_node(const mppi::PipelineConfig& first, const ManagedNodeOptions& options) {
  NodeSettings s;
  std::string err;
  if (!read_settings(first, options.executive.use_build_tree, &s, &err)) {
    std::fprintf(stderr, "%s: %s\n", options.config.c_str(), err.c_str());
    return mppi::exit_code::kBuild;
  }
  ManagedNode node(options, s);
  return node.serve();
}

}  // namespace mppi_run
