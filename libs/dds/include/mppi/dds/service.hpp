// mppi/dds/service.hpp - ROS 2 services on Fast DDS, the way rmw_fastrtps
// puts them on the wire, so that the ROS 2 CLI and rclcpp clients can call a
// service of this process and this process can call theirs.
//
// A service `/ns/name` is two topics: requests on "rq/ns/nameRequest" (type
// pkg::srv::dds_::Srv_Request_) and replies on "rr/ns/nameReply"
// (pkg::srv::dds_::Srv_Response_), reliable, volatile, keep last 10
// (parameters: 1000). The payload is the plain CDR of the struct; a reply is
// matched to its request only by the sample identity that travels beside it:
//  * a client writes each request with WriteParams.related_sample_identity's
//    writer GUID = its reply reader's GUID, and keeps the request's own
//    sequence number (WriteParams.sample_identity() after write) as call id;
//  * a server takes the request's sample identity (writer GUID, sequence
//    number), replaces the GUID by the related one when that is known (the
//    client's reply reader), and writes the reply with that identity as its
//    related_sample_identity. When the GUID names a reader, the reply waits
//    (bounded) until the reply writer has matched that reader, or the first
//    reply to a client that has just started would be lost;
//  * a client takes a reply only when its related identity names its reply
//    reader or its request writer and the sequence number of a call it made.
// One request reader plus one reply writer per service: what rclcpp's
// wait_for_service counts.
//
// Threads: a ServiceHost owns one thread that runs every handler of its
// servers (so a node's handlers never run concurrently) and its periodic
// tasks. Fast DDS's reception threads only take requests and queue them
// (bounded: a flood beyond the queue is dropped and counted, the requests
// already queued are answered). A handler may answer later (return false and
// call ServiceServer::reply() with the id from any thread): an action's
// get_result is answered when the goal ends.
#pragma once

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <deque>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include <fastdds/dds/publisher/DataWriterListener.hpp>
#include <fastdds/dds/subscriber/SampleInfo.hpp>
#include <fastdds/rtps/common/SampleIdentity.h>
#include <fastdds/rtps/common/WriteParams.h>

#include "mppi/dds/participant.hpp"

namespace mppi {
namespace dds {

/// The two DDS topics of a ROS 2 service.
struct ServiceTopics {
  std::string request;  ///< "rq/<ns>/<name>Request"
  std::string reply;    ///< "rr/<ns>/<name>Reply"
};
/// The topics of service `name` in `node_namespace`; a name starting with '/'
/// is absolute, "~/x" is x under the node ("<ns>/<node>/x").
ServiceTopics service_topics(const std::string& node_namespace, const std::string& node_name,
                             const std::string& name);
/// A ROS 2 name in a namespace, with "~/" expanded to the node: "/ns/node/x".
std::string ros_name(const std::string& node_namespace, const std::string& node_name, const std::string& name);

/// Services default QoS (rmw_qos_profile_services_default): reliable, volatile, keep last 10.
QosSpec services_qos();
/// Parameter services QoS (rmw_qos_profile_parameters): reliable, volatile, keep last 1000.
QosSpec parameters_qos();

/// Identifies one request: where the reply goes (the client's reply reader
/// or request writer GUID) and the request's sequence number.
using RequestId = eprosima::fastrtps::rtps::SampleIdentity;

/// The reply identity rmw_fastrtps derives from a received request.
RequestId reply_identity(const fdds::SampleInfo& info);

struct ServiceOptions {
  QosSpec qos = services_qos();
  /// Requests waiting for the handler thread; more are dropped and counted.
  int queue_capacity = 64;
  /// How long a reply waits for the reply writer to match the client's reader.
  double match_timeout = 5.0;
};

/// Counters of one server (all since it was made).
struct ServiceCounters {
  std::uint64_t received = 0;     ///< requests taken from DDS
  std::uint64_t answered = 0;     ///< replies written
  std::uint64_t dropped_full = 0; ///< requests dropped: the queue was full
  std::uint64_t reply_timeouts = 0;  ///< replies dropped: the client's reader never matched
  std::uint64_t undecodable = 0;  ///< requests of this type that did not decode (process-wide)
};

class ServiceHost;

/// The type-independent half of a server: the reply writer and its matching.
class ServiceServerBase {
 public:
  virtual ~ServiceServerBase() = default;
  const std::string& name() const { return name_; }
  ServiceCounters counters() const;

 protected:
  friend class ServiceHost;
  /// Handler thread: runs queued requests (at most `budget`), retries replies
  /// waiting for a match. True if anything was done.
  virtual bool process(int budget) = 0;
  virtual std::uint64_t undecodable() const = 0;
  /// Writes a reply (any thread); waits for the match in the handler thread.
  void write_reply(const RequestId& id, std::shared_ptr<void> response);
  bool retry_replies();  // handler thread
  void wake();

  std::string name_;
  ServiceOptions options_;
  ServiceHost* host_ = nullptr;
  fdds::DataReader* reader_ = nullptr;
  fdds::DataWriter* writer_ = nullptr;
  std::atomic<std::uint64_t> received_{0}, answered_{0}, dropped_full_{0}, reply_timeouts_{0};
  struct PendingReply {
    RequestId id;
    std::shared_ptr<void> response;
    std::chrono::steady_clock::time_point deadline;
  };
  std::mutex reply_mutex_;
  std::deque<PendingReply> replies_;  // waiting for the writer to match the client's reader
  /// The readers the reply writer has matched (Fast DDS 2.x's DataWriter has
  /// no working get_matched_subscriptions()).
  struct MatchListener : fdds::DataWriterListener {
    std::mutex mutex;
    std::vector<fdds::InstanceHandle_t> readers;
    void on_publication_matched(fdds::DataWriter*, const fdds::PublicationMatchedStatus& st) override;
    bool has(const fdds::InstanceHandle_t& h);
  };
  MatchListener matched_;
};

/// A server of one service type (ReqPS/RespPS: fastddsgen PubSubTypes of the
/// Request_ and Response_ structs).
template <class ReqPS, class RespPS>
class ServiceServer final : public ServiceServerBase {
 public:
  using Request = typename ReqPS::type;
  using Response = typename RespPS::type;
  /// Handler thread. Fill *response and return true to answer now; return
  /// false to answer later with reply(id, ...).
  using Handler = std::function<bool(const RequestId& id, const Request& request, Response* response)>;

  /// Answers request `id` (any thread).
  void reply(const RequestId& id, const Response& response) {
    write_reply(id, std::make_shared<Response>(response));
  }

 private:
  friend class ServiceHost;
  struct Listener : fdds::DataReaderListener {
    ServiceServer* self = nullptr;
    void on_data_available(fdds::DataReader* r) override { self->take(r); }
  };
  void take(fdds::DataReader* r) {
    Request req;
    fdds::SampleInfo info;
    bool any = false;
    while (r->take_next_sample(&req, &info) == eprosima::fastrtps::types::ReturnCode_t::RETCODE_OK) {
      if (!info.valid_data) continue;
      received_.fetch_add(1, std::memory_order_relaxed);
      std::lock_guard<std::mutex> lk(queue_mutex_);
      if (static_cast<int>(queue_.size()) >= options_.queue_capacity) {
        dropped_full_.fetch_add(1, std::memory_order_relaxed);
        continue;
      }
      queue_.emplace_back(reply_identity(info), std::move(req));
      req = Request();
      any = true;
    }
    if (any) wake();
  }
  bool process(int budget) override {
    bool did = retry_replies();
    for (int i = 0; i < budget; ++i) {
      std::pair<RequestId, Request> item;
      {
        std::lock_guard<std::mutex> lk(queue_mutex_);
        if (queue_.empty()) break;
        item = std::move(queue_.front());
        queue_.pop_front();
      }
      did = true;
      auto resp = std::make_shared<Response>();
      bool now = true;
      try {
        now = handler_(item.first, item.second, resp.get());
      } catch (const std::exception&) {
        now = false;  // a handler that throws gives no answer; the client times out
      }
      if (now) write_reply(item.first, std::move(resp));
    }
    return did;
  }
  std::uint64_t undecodable() const override { return SafePubSubType<ReqPS>::refused() - undecodable_at_start_; }

  Handler handler_;
  Listener listener_;
  std::mutex queue_mutex_;
  std::deque<std::pair<RequestId, Request>> queue_;
  std::uint64_t undecodable_at_start_ = 0;
};

/// Runs the handlers of its servers and its periodic tasks on one thread.
/// Delete it before the node it was given.
class ServiceHost {
 public:
  explicit ServiceHost(Node* node);
  ~ServiceHost();
  ServiceHost(const ServiceHost&) = delete;
  ServiceHost& operator=(const ServiceHost&) = delete;

  Node& node() const { return *node_; }

  /// A server of service `name` (see service_topics()). Null + one line on failure.
  template <class ReqPS, class RespPS>
  ServiceServer<ReqPS, RespPS>* add_server(const std::string& name,
                                           typename ServiceServer<ReqPS, RespPS>::Handler handler,
                                           const ServiceOptions& options, std::string* error) {
    auto s = std::make_unique<ServiceServer<ReqPS, RespPS>>();
    s->name_ = ros_name(node_->options().node_namespace, node_->options().node_name, name);
    s->options_ = options;
    s->host_ = this;
    s->handler_ = std::move(handler);
    s->listener_.self = s.get();
    s->undecodable_at_start_ = SafePubSubType<ReqPS>::refused();
    const ServiceTopics t = service_topics(node_->options().node_namespace, node_->options().node_name, name);
    // Writer first: a request that arrives at once finds its reply writer.
    s->writer_ = node_->make_writer_raw(t.reply, new SafePubSubType<RespPS>(), options.qos, error, &s->matched_);
    if (!s->writer_) return nullptr;
    s->reader_ = node_->make_reader_raw(t.request, new SafePubSubType<ReqPS>(), options.qos, &s->listener_, error);
    if (!s->reader_) return nullptr;
    auto* raw = s.get();
    std::lock_guard<std::mutex> lk(mutex_);
    servers_.push_back(std::move(s));
    return raw;
  }

  /// Calls fn on the handler thread about every `period_s` seconds.
  void add_periodic(double period_s, std::function<void()> fn);
  /// Runs fn once on the handler thread, soon.
  void post(std::function<void()> fn);
  /// Starts the handler thread (servers may be added before or after).
  void start();
  /// Stops the thread and deletes the servers' readers and writers.
  void stop();

  /// Every server made here, for diagnostics.
  std::vector<const ServiceServerBase*> servers() const;

 private:
  friend class ServiceServerBase;
  void wake();
  void loop();

  Node* node_ = nullptr;
  mutable std::mutex mutex_;
  std::condition_variable cv_;
  bool bell_ = false, running_ = false;
  std::vector<std::unique_ptr<ServiceServerBase>> servers_;
  struct Periodic {
    std::chrono::steady_clock::duration period;
    std::chrono::steady_clock::time_point next;
    std::function<void()> fn;
  };
  std::vector<Periodic> periodic_;
  std::vector<std::function<void()>> posted_;
  std::thread thread_;
};

/// A client of one service (rmw_fastrtps' protocol, see the top of this file).
template <class ReqPS, class RespPS>
class ServiceClient {
 public:
  using Request = typename ReqPS::type;
  using Response = typename RespPS::type;

  /// A client of `name` on `node` (a name as for servers). Null + one line on failure.
  static std::unique_ptr<ServiceClient> create(Node* node, const std::string& name, std::string* error,
                                               const QosSpec& qos = services_qos()) {
    std::unique_ptr<ServiceClient> c(new ServiceClient());
    c->node_ = node;
    c->listener_.self = c.get();
    const ServiceTopics t = service_topics(node->options().node_namespace, node->options().node_name, name);
    c->reader_ = node->make_reader_raw(t.reply, new SafePubSubType<RespPS>(), qos, &c->listener_, error);
    if (!c->reader_) return nullptr;
    c->writer_ = node->make_writer_raw(t.request, new SafePubSubType<ReqPS>(), qos, error);
    if (!c->writer_) return nullptr;
    return c;
  }
  ~ServiceClient() {
    if (writer_) node_->remove(writer_);
    if (reader_) node_->remove(reader_);
  }

  /// True once a server's request reader and reply writer are both matched.
  bool wait_for_service(double timeout_s) {
    const auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(timeout_s);
    while (std::chrono::steady_clock::now() < end) {
      fdds::PublicationMatchedStatus pm;
      fdds::SubscriptionMatchedStatus sm;
      writer_->get_publication_matched_status(pm);
      reader_->get_subscription_matched_status(sm);
      if (pm.current_count > 0 && sm.current_count > 0) return true;
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
    return false;
  }

  /// Sends a request; returns its call id (the request's sequence number), or -1.
  std::int64_t send(const Request& request) {
    eprosima::fastrtps::rtps::WriteParams wp;
    wp.related_sample_identity().writer_guid(reader_->guid());
    std::lock_guard<std::mutex> lk(mutex_);  // the id is known before the reply can come
    if (!writer_->write(const_cast<Request*>(&request), wp)) return -1;
    const std::int64_t id = static_cast<std::int64_t>(wp.sample_identity().sequence_number().to64long());
    waiting_[id];
    return id;
  }
  /// Waits for the reply to call `id`.
  bool wait(std::int64_t id, Response* response, double timeout_s) {
    std::unique_lock<std::mutex> lk(mutex_);
    const bool got = cv_.wait_for(lk, std::chrono::duration<double>(timeout_s), [&] {
      auto it = waiting_.find(id);
      return it != waiting_.end() && it->second.done;
    });
    auto it = waiting_.find(id);
    if (got && response) *response = it->second.response;
    if (it != waiting_.end()) waiting_.erase(it);
    return got;
  }
  /// send() and wait(); false on a write error or no reply within timeout_s.
  bool call(const Request& request, Response* response, double timeout_s) {
    const std::int64_t id = send(request);
    return id >= 0 && wait(id, response, timeout_s);
  }
  /// call() up to `attempts` times, for requests that may be repeated (reads,
  /// a set of the same values). A request written in the instant after this
  /// client matched the server, but before the server's reader matched this
  /// writer, is not delivered (a volatile reader does not get samples written
  /// before it matched): the first call after wait_for_service() should be one
  /// of these.
  bool call_retry(const Request& request, Response* response, int attempts, double attempt_timeout_s) {
    for (int i = 0; i < attempts; ++i)
      if (call(request, response, attempt_timeout_s)) return true;
    return false;
  }
  /// Replies taken that were not for this client (other clients' calls).
  std::uint64_t foreign_replies() const { return foreign_.load(); }

  fdds::DataWriter* request_writer() const { return writer_; }
  fdds::DataReader* reply_reader() const { return reader_; }

 private:
  ServiceClient() = default;
  struct Listener : fdds::DataReaderListener {
    ServiceClient* self = nullptr;
    void on_data_available(fdds::DataReader* r) override { self->take(r); }
  };
  void take(fdds::DataReader* r) {
    Response resp;
    fdds::SampleInfo info;
    while (r->take_next_sample(&resp, &info) == eprosima::fastrtps::types::ReturnCode_t::RETCODE_OK) {
      if (!info.valid_data) continue;
      const auto& g = info.related_sample_identity.writer_guid();
      std::lock_guard<std::mutex> lk(mutex_);
      auto it = waiting_.find(static_cast<std::int64_t>(info.related_sample_identity.sequence_number().to64long()));
      if ((g != reader_->guid() && g != writer_->guid()) || it == waiting_.end()) {
        foreign_.fetch_add(1);
        continue;
      }
      it->second.response = resp;
      it->second.done = true;
      cv_.notify_all();
    }
  }
  struct Call {
    bool done = false;
    Response response;
  };
  Node* node_ = nullptr;
  fdds::DataReader* reader_ = nullptr;
  fdds::DataWriter* writer_ = nullptr;
  Listener listener_;
  std::mutex mutex_;
  std::condition_variable cv_;
  std::map<std::int64_t, Call> waiting_;
  std::atomic<std::uint64_t> foreign_{0};
};

}  // namespace dds
}  // namespace mppi
