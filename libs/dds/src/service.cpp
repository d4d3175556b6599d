// service.cpp - see mppi/dds/service.hpp.
#include "mppi/dds/service.hpp"

#include <algorithm>

#include <fastdds/rtps/common/InstanceHandle.h>

namespace mppi {
namespace dds {

using eprosima::fastrtps::rtps::GUID_t;

std::string ros_name(const std::string& node_namespace, const std::string& node_name, const std::string& name) {
  std::string ns = node_namespace;
  while (!ns.empty() && ns.back() == '/') ns.pop_back();
  if (!ns.empty() && ns[0] != '/') ns = "/" + ns;
  if (!name.empty() && name[0] == '/') return name;
  if (name.rfind("~/", 0) == 0) return ns + "/" + node_name + "/" + name.substr(2);
  return ns + "/" + name;
}

ServiceTopics service_topics(const std::string& node_namespace, const std::string& node_name,
                             const std::string& name) {
  const std::string full = ros_name(node_namespace, node_name, name);
  return {"rq" + full + "Request", "rr" + full + "Reply"};
}

QosSpec services_qos() {
  QosSpec q;
  q.reliable = true;
  q.depth = 10;
  q.transient_local = false;
  return q;
}

QosSpec parameters_qos() {
  QosSpec q = services_qos();
  q.depth = 1000;
  return q;
}

RequestId reply_identity(const fdds::SampleInfo& info) {
  RequestId id = info.sample_identity;
  if (info.related_sample_identity.writer_guid() != GUID_t::unknown())
    id.writer_guid(info.related_sample_identity.writer_guid());
  return id;
}

// ---- ServiceServerBase -----------------------------------------------------
ServiceCounters ServiceServerBase::counters() const {
  ServiceCounters c;
  c.received = received_.load();
  c.answered = answered_.load();
  c.dropped_full = dropped_full_.load();
  c.reply_timeouts = reply_timeouts_.load();
  c.undecodable = undecodable();
  return c;
}

void ServiceServerBase::wake() {
  if (host_) host_->wake();
}

void ServiceServerBase::write_reply(const RequestId& id, std::shared_ptr<void> response) {
  {
    std::lock_guard<std::mutex> lk(reply_mutex_);
    replies_.push_back({id, std::move(response),
                        std::chrono::steady_clock::now() +
                            std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                                std::chrono::duration<double>(options_.match_timeout))});
  }
  wake();
}

bool ServiceServerBase::retry_replies() {
  if (!writer_) return false;  // stopped
  std::deque<PendingReply> todo;
  {
    std::lock_guard<std::mutex> lk(reply_mutex_);
    if (replies_.empty()) return false;
    todo.swap(replies_);
  }
  const auto now = std::chrono::steady_clock::now();
  std::deque<PendingReply> later;
  bool did = false;
  for (auto& r : todo) {
    const GUID_t& to = r.id.writer_guid();
    // A reply for a reader waits until this writer has matched it (a reply for
    // a request writer's GUID goes out at once: the client reads it with
    // whatever reader it has).
    const bool needs_match = to.entityId.is_reader();
    const bool ready = !needs_match || matched_.has(fdds::InstanceHandle_t(to));
    if (!ready) {
      if (now < r.deadline) later.push_back(std::move(r));
      else reply_timeouts_.fetch_add(1);
      continue;
    }
    eprosima::fastrtps::rtps::WriteParams wp;
    wp.related_sample_identity(r.id);
    if (writer_->write(r.response.get(), wp)) answered_.fetch_add(1);
    did = true;
  }
  if (!later.empty()) {
    std::lock_guard<std::mutex> lk(reply_mutex_);
    for (auto& r : later) replies_.push_back(std::move(r));
  }
  return did;
}

void ServiceServerBase::MatchListener::on_publication_matched(fdds::DataWriter*,
                                                              const fdds::PublicationMatchedStatus& st) {
  std::lock_guard<std::mutex> lk(mutex);
  auto it = std::find(readers.begin(), readers.end(), st.last_subscription_handle);
  if (st.current_count_change > 0 && it == readers.end()) readers.push_back(st.last_subscription_handle);
  if (st.current_count_change < 0 && it != readers.end()) readers.erase(it);
}

bool ServiceServerBase::MatchListener::has(const fdds::InstanceHandle_t& h) {
  std::lock_guard<std::mutex> lk(mutex);
  return std::find(readers.begin(), readers.end(), h) != readers.end();
}

// ---- ServiceHost -------------------------------------------------------------
ServiceHost::ServiceHost(Node* node) : node_(node) {}

ServiceHost::~ServiceHost() { stop(); }

void ServiceHost::wake() {
  {
    std::lock_guard<std::mutex> lk(mutex_);
    bell_ = true;
  }
  cv_.notify_one();
}

void ServiceHost::add_periodic(double period_s, std::function<void()> fn) {
  std::lock_guard<std::mutex> lk(mutex_);
  Periodic p;
  p.period = std::chrono::duration_cast<std::chrono::steady_clock::duration>(std::chrono::duration<double>(period_s));
  p.next = std::chrono::steady_clock::now();
  p.fn = std::move(fn);
  periodic_.push_back(std::move(p));
}

void ServiceHost::post(std::function<void()> fn) {
  {
    std::lock_guard<std::mutex> lk(mutex_);
    posted_.push_back(std::move(fn));
    bell_ = true;
  }
  cv_.notify_one();
}

void ServiceHost::start() {
  std::lock_guard<std::mutex> lk(mutex_);
  if (running_) return;
  running_ = true;
  thread_ = std::thread([this] { loop(); });
}

void ServiceHost::stop() {
  {
    std::lock_guard<std::mutex> lk(mutex_);
    running_ = false;
  }
  cv_.notify_all();
  if (thread_.joinable()) thread_.join();
  // The servers stay (their counters are read after the stop); their readers
  // and writers go, so no listener runs any more.
  std::vector<ServiceServerBase*> servers;
  {
    std::lock_guard<std::mutex> lk(mutex_);
    periodic_.clear();
    posted_.clear();
    for (auto& s : servers_) servers.push_back(s.get());
  }
  for (auto* s : servers) {  // outside the lock: a listener that runs now may wake() the host
    // The last replies (a shutdown's: queued by the last handler, written by the thread's next
    // round, which a stop right after it does not run) go out now and reach their clients
    // (reliable: a bounded wait for the acknowledgements) before the writer goes.
    if (s->writer_) {
      s->retry_replies();
      s->writer_->wait_for_acknowledgments(eprosima::fastrtps::Duration_t(1, 0));
    }
    if (s->reader_) node_->remove(s->reader_);
    if (s->writer_) node_->remove(s->writer_);
    s->reader_ = nullptr;
    s->writer_ = nullptr;
  }
}

std::vector<const ServiceServerBase*> ServiceHost::servers() const {
  std::lock_guard<std::mutex> lk(mutex_);
  std::vector<const ServiceServerBase*> out;
  for (const auto& s : servers_) out.push_back(s.get());
  return out;
}

void ServiceHost::loop() {
  constexpr int kBudget = 16;  // requests per server per round: no service starves the others
  for (;;) {
    std::vector<ServiceServerBase*> servers;
    std::vector<std::function<void()>> posted;
    std::vector<std::function<void()>> due;
    {
      std::unique_lock<std::mutex> lk(mutex_);
      cv_.wait_for(lk, std::chrono::milliseconds(10), [&] { return bell_ || !running_; });
      if (!running_) return;
      bell_ = false;
      for (auto& s : servers_) servers.push_back(s.get());
      posted.swap(posted_);
      const auto now = std::chrono::steady_clock::now();
      for (auto& p : periodic_) {
        if (now >= p.next) {
          p.next = std::max(p.next + p.period, now);
          due.push_back(p.fn);
        }
      }
    }
    for (auto& fn : posted) fn();
    for (auto& fn : due) fn();
    bool more = false;
    for (auto* s : servers) more |= s->process(kBudget);
    if (more) {
      std::lock_guard<std::mutex> lk(mutex_);
      bell_ = true;  // go round again at once: queued work or replies waiting for a match
    }
  }
}

}  // namespace dds
}  // namespace mppi
