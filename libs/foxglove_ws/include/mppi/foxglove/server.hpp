// mppi/foxglove/server.hpp - a Foxglove WebSocket server (subprotocol
// foxglove.websocket.v1, https://github.com/foxglove/ws-protocol): serverInfo,
// advertise with schemas, subscribe/unsubscribe, binary message data frames
// and time frames (simulated time). Boost.Beast on one I/O thread of its own.
//
// publish() and time() may be called from any thread and never block: the
// frame is handed to the I/O thread, which queues it for each subscribed
// client. A client's queue is bounded (messages and bytes): a slow client
// loses messages (counted), never slows the caller. A client that sends
// garbage (not JSON, unknown ops, unknown channels or subscriptions, binary
// frames) gets a status message and stays connected; an oversized frame or a
// request that is not a foxglove.websocket.v1 upgrade closes that connection.
// No authentication: bind loopback unless the network is trusted.
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

namespace mppi::foxglove {

struct Channel {
  std::uint32_t id = 0;           ///< advertised channel id (unique, > 0)
  std::string topic;
  std::string encoding;           ///< "cdr"
  std::string schema_name;        ///< "nav_msgs/msg/Odometry"
  std::string schema;             ///< the schema text
  std::string schema_encoding;    ///< "ros2msg"
  bool latched = false;           ///< the last message is sent to each new subscriber
};

struct ServerOptions {
  std::string address = "127.0.0.1";
  int port = 8765;                       ///< 0: any free port (port() tells)
  std::string name = "mppi";             ///< serverInfo.name
  bool time = false;                     ///< capability "time": time() frames (simulated clock)
  std::size_t max_queue_messages = 512;  ///< per client
  std::size_t max_queue_bytes = 16u << 20;  ///< per client
  std::size_t max_client_frame = 1u << 16;  ///< bytes of one frame from a client
};

struct ServerStats {
  std::uint64_t clients = 0;          ///< accepted since start
  std::uint64_t dropped = 0;          ///< message frames a full client queue refused
  std::uint64_t sent = 0;             ///< message frames written
  std::uint64_t refused_requests = 0; ///< connections closed for a bad handshake or frame
  std::uint64_t status_sent = 0;      ///< status messages (answers to bad client messages)
};

struct ServerImpl;

class Server {
 public:
  Server();
  ~Server();  ///< stop()
  Server(const Server&) = delete;
  Server& operator=(const Server&) = delete;

  /// Binds, listens and starts the I/O thread. False + one line (e.g. the port in use).
  bool start(const ServerOptions& options, std::vector<Channel> channels, std::string* error);
  int port() const;
  /// A message on `channel` at `time_ns` (payload copied).
  void publish(std::uint32_t channel, std::uint64_t time_ns, const std::string& payload);
  /// A time frame to every client (capability "time").
  void time(std::uint64_t time_ns);
  /// True when some client subscribes to `channel` (or it is latched).
  bool wanted(std::uint32_t channel) const;
  /// Closes every connection and joins the I/O thread.
  void stop();
  ServerStats stats() const;

 private:
  std::shared_ptr<ServerImpl> impl_;
};

}  // namespace mppi::foxglove
