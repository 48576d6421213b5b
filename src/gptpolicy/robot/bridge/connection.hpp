// The bridge's transport: one WebSocket connection (Boost.Beast over TCP) with its own I/O
// thread that reads frames into a queue and writes queued frames in order, so that either side
// can send heartbeats and stop requests while it waits for something else. Addresses, the
// loopback rule and the shared token file live here too.
#pragma once

#include <chrono>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

namespace gptpolicy::robot::bridge {

//! A host and a TCP port (and the WebSocket path of a client URL).
struct Endpoint {
  std::string host;
  std::uint16_t port = 0;
  std::string path = "/";
  std::string to_string() const;  //!< "ws://host:port/path"
};

inline constexpr std::uint16_t kDefaultPort = 8765;

//! "ws://HOST:PORT[/PATH]"; throws std::invalid_argument saying what is wrong.
Endpoint parse_robot_url(const std::string& url);
//! "HOST:PORT", "HOST" (the default port) or ":PORT" (loopback); port 0 picks a free one.
//! Throws std::invalid_argument.
Endpoint parse_listen_address(const std::string& address);
//! 127.0.0.0/8, ::1 and "localhost".
bool is_loopback_host(const std::string& host);
//! The shared token: the file's first line, 16 to 4096 printable bytes. Throws
//! std::runtime_error naming the file (missing, unreadable, empty, too short, readable by
//! others).
std::string read_token_file(const std::filesystem::path& file);
//! Equal without a timing side channel.
bool tokens_equal(const std::string& a, const std::string& b);

//! The peer went away or the connection broke; what() says how.
class ConnectionClosed : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct Frame {
  bool binary = false;
  std::string data;
};

class Connection {
 public:
  //! Connects and does the WebSocket handshake within timeout_s. Throws ConnectionClosed
  //! ("cannot connect to ws://...: <reason>").
  static std::unique_ptr<Connection> connect(const Endpoint& endpoint, double timeout_s);
  ~Connection();
  Connection(const Connection&) = delete;
  Connection& operator=(const Connection&) = delete;

  //! Queued and written in order by the I/O thread. Throws ConnectionClosed once closed.
  void send_text(std::string text);
  void send_binary(std::string bytes);
  //! The next frame not taken by the filter, waiting up to timeout_s: nullopt when none came.
  //! Throws ConnectionClosed when the connection closed and nothing is queued.
  std::optional<Frame> receive(double timeout_s);
  //! Called on the I/O thread for every incoming frame before it is queued; returning true
  //! takes it (heartbeats, stop requests). Set before frames are expected.
  void set_filter(std::function<bool(const Frame&)> filter);
  //! Sends make() every period_s from the I/O thread until the connection closes.
  void start_heartbeat(double period_s, std::function<std::string()> make);
  //! Seconds since the last frame arrived (any frame, heartbeats included).
  double seconds_since_receive() const;
  bool is_open() const;
  //! Why it closed ("" while open).
  std::string close_reason() const;
  std::string peer() const;  //!< "ADDRESS:PORT" of the other side
  //! Sends a close frame and ends the I/O thread; idempotent.
  void close();

  struct Impl;

 private:
  explicit Connection(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
  friend class Listener;
};

//! A bound TCP port that accepts WebSocket connections.
class Listener {
 public:
  //! Binds and listens. Throws std::runtime_error ("cannot listen on HOST:PORT: ...").
  explicit Listener(const Endpoint& endpoint);
  ~Listener();
  std::uint16_t port() const;  //!< the bound port (the chosen one for port 0)
  //! The next connection with its handshake done, or nullptr after timeout_s or an interrupt
  //! (interrupt::request()). A failed handshake is skipped (nullptr).
  std::unique_ptr<Connection> accept(double timeout_s);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace gptpolicy::robot::bridge
