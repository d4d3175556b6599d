#include "mppi/foxglove/server.hpp"

#include "mppi/foxglove/client_messages.hpp"

#include <atomic>
#include <deque>
#include <map>
#include <mutex>
#include <set>
#include <thread>
#include <unordered_map>

#include <boost/asio.hpp>
#include <boost/beast/core.hpp>
#include <boost/beast/http.hpp>
#include <boost/beast/websocket.hpp>
#include <nlohmann/json.hpp>

namespace mppi::foxglove {

namespace net = boost::asio;
namespace beast = boost::beast;
namespace http = beast::http;
namespace websocket = beast::websocket;
using tcp = net::ip::tcp;
using nlohmann::json;

namespace {
constexpr const char* kSubprotocol = "foxglove.websocket.v1";
constexpr std::size_t kMaxPendingPosts = 8192;

void put_u32(std::string& b, std::uint32_t v) { for (int i = 0; i < 4; ++i) b.push_back(static_cast<char>(v >> (8 * i))); }
void put_u64(std::string& b, std::uint64_t v) { for (int i = 0; i < 8; ++i) b.push_back(static_cast<char>(v >> (8 * i))); }

/// True when the comma-separated Sec-WebSocket-Protocol list offers ours.
bool offers_subprotocol(beast::string_view list) {
  std::string s(list);
  std::size_t at = 0;
  while (at <= s.size()) {
    std::size_t end = s.find(',', at);
    if (end == std::string::npos) end = s.size();
    std::string item = s.substr(at, end - at);
    const auto b = item.find_first_not_of(" \t"), e = item.find_last_not_of(" \t");
    if (b != std::string::npos && item.substr(b, e - b + 1) == kSubprotocol) return true;
    at = end + 1;
  }
  return false;
}
}  // namespace

struct Session;

struct ServerImpl : std::enable_shared_from_this<ServerImpl> {
  net::io_context ioc;
  tcp::acceptor acceptor{ioc};
  ServerOptions opt;
  std::vector<Channel> channels;
  std::unordered_map<std::uint32_t, std::size_t> index;  // channel id -> position
  std::unique_ptr<std::atomic<int>[]> subscribers;        // per position
  std::vector<std::pair<std::uint64_t, std::shared_ptr<const std::string>>> latched;  // I/O thread
  std::set<std::shared_ptr<Session>> sessions;  // I/O thread
  std::thread thread;
  std::atomic<int> port{0};
  std::atomic<std::size_t> pending{0}, open_sessions{0};
  std::atomic<std::uint64_t> clients{0}, dropped{0}, sent{0}, refused{0}, status_sent{0};
  std::string advertise;  // the advertise message (JSON)

  void do_accept();
  void deliver(std::size_t pos, std::uint64_t ns, const std::shared_ptr<const std::string>& payload);
  void deliver_time(std::uint64_t ns);
};

struct Session : std::enable_shared_from_this<Session> {
  Session(tcp::socket s, ServerImpl* impl) : ws(std::move(s)), impl(impl) {}
  struct Out {
    std::shared_ptr<const std::string> data;
    bool binary;
    bool message;  // a message data frame (counted as sent)
  };
  websocket::stream<beast::tcp_stream> ws;
  ServerImpl* impl;
  beast::flat_buffer buf;
  std::unique_ptr<http::request_parser<http::empty_body>> parser;
  std::map<std::uint32_t, std::size_t> subs;  // subscription id -> channel position
  std::deque<Out> queue;
  std::size_t queued_bytes = 0;
  bool writing = false, open = false;

  void run() {
    parser = std::make_unique<http::request_parser<http::empty_body>>();
    parser->header_limit(16 * 1024);
    beast::get_lowest_layer(ws).expires_after(std::chrono::seconds(10));
    auto self = shared_from_this();
    http::async_read(beast::get_lowest_layer(ws), buf, *parser,
                     [self](beast::error_code ec, std::size_t) { self->on_request(ec); });
  }
  void refuse() {
    ++impl->refused;
    beast::error_code ignored;
    beast::get_lowest_layer(ws).socket().shutdown(tcp::socket::shutdown_both, ignored);
    beast::get_lowest_layer(ws).socket().close(ignored);
  }
  void on_request(beast::error_code ec) {
    if (ec) return refuse();
    const auto& req = parser->get();
    if (!websocket::is_upgrade(req) || !offers_subprotocol(req[http::field::sec_websocket_protocol])) {
      // A plain HTTP request or another protocol: a 400 with the reason, then close.
      auto res = std::make_shared<http::response<http::string_body>>(http::status::bad_request, req.version());
      res->set(http::field::content_type, "text/plain");
      res->body() = std::string("a Foxglove WebSocket server: connect with the subprotocol ") + kSubprotocol + "\n";
      res->prepare_payload();
      auto self = shared_from_this();
      http::async_write(beast::get_lowest_layer(ws), *res,
                        [self, res](beast::error_code, std::size_t) { self->refuse(); });
      return;
    }
    beast::get_lowest_layer(ws).expires_never();
    ws.set_option(websocket::stream_base::timeout::suggested(beast::role_type::server));
    ws.set_option(websocket::stream_base::decorator([](websocket::response_type& res) {
      res.set(http::field::sec_websocket_protocol, kSubprotocol);
      res.set(http::field::server, "mppi");
    }));
    ws.read_message_max(impl->opt.max_client_frame);
    auto self = shared_from_this();
    ws.async_accept(req, [self](beast::error_code e) { self->on_accept(e); });
  }
  void on_accept(beast::error_code ec) {
    if (ec) return refuse();
    open = true;
    ++impl->clients;
    ++impl->open_sessions;
    impl->sessions.insert(shared_from_this());
    json info = {{"op", "serverInfo"},
                 {"name", impl->opt.name},
                 {"capabilities", impl->opt.time ? json::array({"time"}) : json::array()},
                 {"supportedEncodings", json::array()},
                 {"metadata", json::object()},
                 {"sessionId", std::to_string(impl->clients.load())}};
    send_text(info.dump());
    send_text(impl->advertise);
    do_read();
  }
  void close_session() {
    if (!open) return;
    open = false;
    --impl->open_sessions;
    for (const auto& s : subs) --impl->subscribers[s.second];
    subs.clear();
    impl->sessions.erase(shared_from_this());
  }
  void do_read() {
    auto self = shared_from_this();
    ws.async_read(buf, [self](beast::error_code ec, std::size_t) { self->on_read(ec); });
  }
  void on_read(beast::error_code ec) {
    if (ec) {
      if (ec == websocket::error::message_too_big) ++impl->refused;
      close_session();
      return;
    }
    if (!ws.got_text()) {
      status(2, "binary messages from clients are not supported (the server has no clientPublish capability)");
    } else {
      handle(beast::buffers_to_string(buf.data()));
    }
    buf.consume(buf.size());
    do_read();
  }
  void status(int level, const std::string& message) {
    ++impl->status_sent;
    send_text(json{{"op", "status"}, {"level", level}, {"message", message}}.dump());
  }
  void handle(const std::string& text) {
    const ClientRequest r = parse_client_message(text);
    for (const auto& st : r.statuses) status(st.first, st.second);
    for (const auto& [id, ch] : r.subscribe) {
      const auto it = impl->index.find(ch);
      if (it == impl->index.end()) {
        status(1, "subscribe: unknown channel " + std::to_string(ch));
        continue;
      }
      if (subs.count(id)) {
        status(1, "subscribe: subscription id " + std::to_string(id) + " is already in use");
        continue;
      }
      subs[id] = it->second;
      ++impl->subscribers[it->second];
      const auto& last = impl->latched[it->second];
      if (last.second) enqueue_message(id, last.first, *last.second);
    }
    for (const std::uint32_t id : r.unsubscribe) {
      const auto it = subs.find(id);
      if (it == subs.end()) {
        status(1, "unsubscribe: unknown subscription " + std::to_string(id));
        continue;
      }
      --impl->subscribers[it->second];
      subs.erase(it);
    }
  }
  void send_text(std::string s) {
    queued_bytes += s.size();
    queue.push_back({std::make_shared<const std::string>(std::move(s)), false, false});
    if (!writing) do_write();
  }
  /// A bounded frame: refused (counted) when the client's queue is full.
  bool enqueue_bounded(std::shared_ptr<const std::string> frame) {
    if (queue.size() >= impl->opt.max_queue_messages || queued_bytes + frame->size() > impl->opt.max_queue_bytes) {
      ++impl->dropped;
      return false;
    }
    queued_bytes += frame->size();
    queue.push_back({std::move(frame), true, true});
    if (!writing) do_write();
    return true;
  }
  void enqueue_message(std::uint32_t sub, std::uint64_t ns, const std::string& payload) {
    auto f = std::make_shared<std::string>();
    f->reserve(13 + payload.size());
    f->push_back(0x01);
    put_u32(*f, sub);
    put_u64(*f, ns);
    *f += payload;
    enqueue_bounded(std::move(f));
  }
  void do_write() {
    if (!open || queue.empty()) {
      writing = false;
      return;
    }
    writing = true;
    ws.binary(queue.front().binary);
    auto self = shared_from_this();
    ws.async_write(net::buffer(*queue.front().data), [self](beast::error_code ec, std::size_t) {
      if (self->queue.empty()) return;
      const Out& o = self->queue.front();
      self->queued_bytes -= o.data->size();
      if (o.message && !ec) ++self->impl->sent;
      self->queue.pop_front();
      if (ec) {
        self->writing = false;
        self->close_session();
        return;
      }
      self->do_write();
    });
  }
};

void ServerImpl::do_accept() {
  auto self = shared_from_this();
  acceptor.async_accept([self](beast::error_code ec, tcp::socket s) {
    if (ec == net::error::operation_aborted || !self->acceptor.is_open()) return;
    if (!ec) std::make_shared<Session>(std::move(s), self.get())->run();
    self->do_accept();
  });
}

void ServerImpl::deliver(std::size_t pos, std::uint64_t ns, const std::shared_ptr<const std::string>& payload) {
  --pending;
  if (channels[pos].latched) latched[pos] = {ns, payload};
  for (const auto& s : std::vector<std::shared_ptr<Session>>(sessions.begin(), sessions.end()))
    for (const auto& sub : s->subs)
      if (sub.second == pos) s->enqueue_message(sub.first, ns, *payload);
}

void ServerImpl::deliver_time(std::uint64_t ns) {
  --pending;
  std::string f;
  f.push_back(0x02);
  put_u64(f, ns);
  auto frame = std::make_shared<const std::string>(std::move(f));
  for (const auto& s : std::vector<std::shared_ptr<Session>>(sessions.begin(), sessions.end()))
    s->enqueue_bounded(frame);
}

Server::Server() = default;
Server::~Server() { stop(); }

bool Server::start(const ServerOptions& options, std::vector<Channel> channels, std::string* error) {
  stop();
  auto impl = std::make_shared<ServerImpl>();
  impl->opt = options;
  impl->channels = std::move(channels);
  impl->subscribers = std::make_unique<std::atomic<int>[]>(impl->channels.size());
  impl->latched.resize(impl->channels.size());
  json adv = {{"op", "advertise"}, {"channels", json::array()}};
  for (std::size_t i = 0; i < impl->channels.size(); ++i) {
    const Channel& c = impl->channels[i];
    impl->subscribers[i] = 0;
    impl->index[c.id] = i;
    adv["channels"].push_back({{"id", c.id},
                               {"topic", c.topic},
                               {"encoding", c.encoding},
                               {"schemaName", c.schema_name},
                               {"schema", c.schema},
                               {"schemaEncoding", c.schema_encoding}});
  }
  impl->advertise = adv.dump();
  const std::string where = options.address + ":" + std::to_string(options.port);
  beast::error_code ec;
  const auto address = net::ip::make_address(options.address, ec);
  if (ec) {
    if (error) *error = "foxglove: '" + options.address + "' is not an IP address";
    return false;
  }
  const tcp::endpoint ep(address, static_cast<unsigned short>(options.port));
  impl->acceptor.open(ep.protocol(), ec);
  if (!ec) impl->acceptor.set_option(net::socket_base::reuse_address(true), ec);
  if (!ec) impl->acceptor.bind(ep, ec);
  if (!ec) impl->acceptor.listen(net::socket_base::max_listen_connections, ec);
  if (ec) {
    if (error)
      *error = "foxglove: cannot listen on " + where + ": " + ec.message() +
               (ec == net::error::address_in_use ? " (another mppi_run or bridge? choose run.foxglove.port, 0 = any free port)"
                                                 : "");
    return false;
  }
  impl->port = impl->acceptor.local_endpoint().port();
  impl->do_accept();
  impl->thread = std::thread([raw = impl.get()] { raw->ioc.run(); });
  impl_ = std::move(impl);
  return true;
}

int Server::port() const { return impl_ ? impl_->port.load() : 0; }

bool Server::wanted(std::uint32_t channel) const {
  if (!impl_) return false;
  const auto it = impl_->index.find(channel);
  if (it == impl_->index.end()) return false;
  return impl_->channels[it->second].latched || impl_->subscribers[it->second].load(std::memory_order_relaxed) > 0;
}

void Server::publish(std::uint32_t channel, std::uint64_t time_ns, const std::string& payload) {
  if (!impl_) return;
  const auto it = impl_->index.find(channel);
  if (it == impl_->index.end()) return;
  const std::size_t pos = it->second;
  if (!impl_->channels[pos].latched && impl_->subscribers[pos].load(std::memory_order_relaxed) <= 0) return;
  if (impl_->pending.load() >= kMaxPendingPosts) {  // the I/O thread is behind: lose it here
    ++impl_->dropped;
    return;
  }
  ++impl_->pending;
  auto p = std::make_shared<const std::string>(payload);
  net::post(impl_->ioc, [impl = impl_, pos, time_ns, p] { impl->deliver(pos, time_ns, p); });
}

void Server::time(std::uint64_t time_ns) {
  if (!impl_ || !impl_->opt.time || impl_->open_sessions.load() == 0) return;
  if (impl_->pending.load() >= kMaxPendingPosts) return;
  ++impl_->pending;
  net::post(impl_->ioc, [impl = impl_, time_ns] { impl->deliver_time(time_ns); });
}

void Server::stop() {
  if (!impl_) return;
  auto impl = std::move(impl_);
  net::post(impl->ioc, [raw = impl.get()] {
    beast::error_code ignored;
    raw->acceptor.close(ignored);
    for (const auto& s : std::vector<std::shared_ptr<Session>>(raw->sessions.begin(), raw->sessions.end())) {
      beast::get_lowest_layer(s->ws).socket().shutdown(tcp::socket::shutdown_both, ignored);
      beast::get_lowest_layer(s->ws).socket().close(ignored);
      s->close_session();
    }
  });
  // Let the closes run, then end the loop.
  net::post(impl->ioc, [raw = impl.get()] { raw->ioc.stop(); });
  if (impl->thread.joinable()) impl->thread.join();
  // The handlers of the operations the closes cancelled may still be queued (the stop above can
  // run first); they hold the sessions and the accept loop's reference to impl: run them now, on
  // this thread (every socket is closed, so each completes with an error and starts nothing new).
  impl->ioc.restart();
  for (int i = 0; i < 64 && impl->ioc.poll() > 0; ++i) {
  }
  impl->sessions.clear();
}

ServerStats Server::stats() const {
  ServerStats s;
  if (!impl_) return s;
  s.clients = impl_->clients;
  s.dropped = impl_->dropped;
  s.sent = impl_->sent;
  s.refused_requests = impl_->refused;
  s.status_sent = impl_->status_sent;
  return s;
}

}  // namespace mppi::foxglove
