#include "gptpolicy/robot/bridge/connection.hpp"

#include <sys/stat.h>

#include <utility>  // before Boost 1.74, whose awaitable.hpp uses std::exchange without it

#include <atomic>
#include <boost/asio.hpp>
#include <boost/beast/core.hpp>
#include <boost/beast/websocket.hpp>
#include <condition_variable>
#include <deque>
#include <fstream>
#include <mutex>
#include <thread>

#include "gptpolicy/interrupt.hpp"
#include "gptpolicy/robot/bridge/protocol.hpp"

namespace gptpolicy::robot::bridge {

namespace net = boost::asio;
namespace beast = boost::beast;
namespace websocket = beast::websocket;
using tcp = net::ip::tcp;

namespace {

std::int64_t steady_ns() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(
             std::chrono::steady_clock::now().time_since_epoch())
      .count();
}

std::uint16_t parse_port(const std::string& text, const std::string& what) {
  if (text.empty() || text.size() > 5 || text.find_first_not_of("0123456789") != std::string::npos)
    throw std::invalid_argument(what + ": \"" + text + "\" is not a port number");
  const int port = std::stoi(text);
  if (port > 65535) throw std::invalid_argument(what + ": port " + text + " is over 65535");
  return static_cast<std::uint16_t>(port);
}

//! Splits "HOST:PORT" (HOST may be "[v6]"); the port is "" when there is none.
std::pair<std::string, std::string> split_host_port(const std::string& s) {
  if (!s.empty() && s[0] == '[') {
    const auto close = s.find(']');
    if (close == std::string::npos) throw std::invalid_argument("\"" + s + "\": unclosed [");
    const std::string rest = s.substr(close + 1);
    if (!rest.empty() && rest[0] != ':') throw std::invalid_argument("\"" + s + "\": junk after ]");
    return {s.substr(1, close - 1), rest.empty() ? "" : rest.substr(1)};
  }
  const auto colon = s.rfind(':');
  if (colon == std::string::npos) return {s, ""};
  return {s.substr(0, colon), s.substr(colon + 1)};
}

void check_host(const std::string& host, const std::string& what) {
  if (host.empty()) throw std::invalid_argument(what + ": the host is empty");
  if (host.size() > 253 ||
      host.find_first_not_of("abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ0123456789.-:") !=
          std::string::npos)
    throw std::invalid_argument(what + ": \"" + host + "\" is not a host name or address");
}

}  // namespace

std::string Endpoint::to_string() const {
  const bool v6 = host.find(':') != std::string::npos;
  return "ws://" + (v6 ? "[" + host + "]" : host) + ":" + std::to_string(port) + path;
}

Endpoint parse_robot_url(const std::string& url) {
  const std::string what = "robot URL \"" + url + "\"";
  if (url.rfind("ws://", 0) != 0)
    throw std::invalid_argument(what + ": must start with ws:// (ws://HOST:PORT)");
  std::string rest = url.substr(5);
  Endpoint e;
  const auto slash = rest.find('/');
  if (slash != std::string::npos) {
    e.path = rest.substr(slash);
    rest = rest.substr(0, slash);
  }
  if (e.path.size() > 256 || e.path.find_first_of(" \t\r\n?#") != std::string::npos)
    throw std::invalid_argument(what + ": the path is not plain");
  auto [host, port] = split_host_port(rest);
  check_host(host, what);
  e.host = host;
  e.port = port.empty() ? kDefaultPort : parse_port(port, what);
  if (e.port == 0) throw std::invalid_argument(what + ": port 0 is not a server's port");
  return e;
}

Endpoint parse_listen_address(const std::string& address) {
  const std::string what = "listen address \"" + address + "\"";
  auto [host, port] = split_host_port(address);
  Endpoint e;
  e.host = host.empty() ? "127.0.0.1" : host;
  check_host(e.host, what);
  e.port = port.empty() ? kDefaultPort : parse_port(port, what);
  return e;
}

bool is_loopback_host(const std::string& host) {
  if (host == "localhost" || host == "::1") return true;
  boost::system::error_code ec;
  const auto a = net::ip::make_address(host, ec);
  return !ec && a.is_loopback();
}

std::string read_token_file(const std::filesystem::path& file) {
  const std::string what = "token file " + file.string();
  struct stat st {};
  if (::stat(file.c_str(), &st) != 0) throw std::runtime_error(what + ": cannot be read");
  if (!S_ISREG(st.st_mode)) throw std::runtime_error(what + ": is not a regular file");
  if (st.st_mode & (S_IRWXG | S_IRWXO))
    throw std::runtime_error(what + ": is readable by others (chmod 600 " + file.string() + ")");
  std::ifstream in(file);
  std::string line;
  if (!in || !std::getline(in, line)) throw std::runtime_error(what + ": is empty");
  while (!line.empty() && (line.back() == '\r' || line.back() == ' ')) line.pop_back();
  if (line.size() < 16) throw std::runtime_error(what + ": the token must be at least 16 bytes");
  if (line.size() > 4096) throw std::runtime_error(what + ": the token is longer than 4096 bytes");
  for (unsigned char c : line)
    if (c < 0x21 || c > 0x7e) throw std::runtime_error(what + ": the token must be printable ASCII");
  return line;
}

bool tokens_equal(const std::string& a, const std::string& b) {
  // Every byte of the longer one is looked at, whatever differs first.
  const std::size_t n = std::max(a.size(), b.size());
  unsigned char diff = a.size() == b.size() ? 0 : 1;
  for (std::size_t i = 0; i < n; ++i) {
    const unsigned char x = i < a.size() ? static_cast<unsigned char>(a[i]) : 0;
    const unsigned char y = i < b.size() ? static_cast<unsigned char>(b[i]) : 0;
    diff |= static_cast<unsigned char>(x ^ y);
  }
  return diff == 0 && !b.empty();
}

struct Connection::Impl {
  net::io_context ioc;
  std::optional<net::executor_work_guard<net::io_context::executor_type>> work;
  websocket::stream<tcp::socket> stream{ioc};
  beast::flat_buffer buffer;
  std::deque<Frame> out;  // I/O thread only
  bool writing = false;   // I/O thread only
  bool closing = false;   // I/O thread only: close once the queue is written
  std::mutex mu;
  std::condition_variable cv;
  std::deque<Frame> in;
  std::atomic<bool> closed{false};
  std::string reason;
  std::function<bool(const Frame&)> filter;
  std::atomic<std::int64_t> last_rx_ns{steady_ns()};
  net::steady_timer heartbeat{ioc};
  double heartbeat_period_s = 0.0;
  std::function<std::string()> heartbeat_make;
  std::thread thread;
  std::string peer;

  void start() {
    beast::error_code ec;
    stream.next_layer().set_option(tcp::no_delay(true), ec);  // small messages go at once
    stream.next_layer().set_option(net::socket_base::keep_alive(true), ec);
    const auto ep = stream.next_layer().remote_endpoint(ec);
    if (!ec) peer = ep.address().to_string() + ":" + std::to_string(ep.port());
    stream.read_message_max(kMaxBinaryBytes + 1024);
    stream.auto_fragment(false);
    work.emplace(net::make_work_guard(ioc));
    read();
    thread = std::thread([this] { ioc.run(); });
  }

  void read() {
    stream.async_read(buffer, [this](beast::error_code ec, std::size_t) { on_read(ec); });
  }

  void on_read(beast::error_code ec) {
    if (ec) {
      mark_closed(ec == websocket::error::closed ? "the peer closed the connection"
                                                  : "the connection broke (" + ec.message() + ")");
      return;
    }
    Frame f{!stream.got_text(), beast::buffers_to_string(buffer.data())};
    buffer.consume(buffer.size());
    last_rx_ns.store(steady_ns());
    std::function<bool(const Frame&)> take;
    {
      std::lock_guard lock(mu);
      take = filter;
    }
    if (!take || !take(f)) {
      std::lock_guard lock(mu);
      in.push_back(std::move(f));
      cv.notify_all();
    }
    read();
  }

  void mark_closed(const std::string& why) {
    {
      std::lock_guard lock(mu);
      if (!closed.exchange(true)) reason = why;
      cv.notify_all();
    }
    heartbeat.cancel();
    work.reset();
    beast::error_code ignored;
    stream.next_layer().close(ignored);
  }

  void enqueue(Frame f) {
    if (closed.load()) {
      std::lock_guard lock(mu);
      throw ConnectionClosed("robot bridge: " + reason);
    }
    net::post(ioc, [this, f = std::move(f)]() mutable {
      if (closed.load() || closing) return;
      out.push_back(std::move(f));
      if (!writing) write_next();
    });
  }

  void write_next() {
    writing = true;
    stream.binary(out.front().binary);
    stream.async_write(net::buffer(out.front().data), [this](beast::error_code ec, std::size_t) {
      out.pop_front();
      if (ec) {
        writing = false;
        mark_closed("the connection broke while sending (" + ec.message() + ")");
        return;
      }
      if (!out.empty()) {
        write_next();
        return;
      }
      writing = false;
      if (closing) close_now();
    });
  }

  //! The close handshake, after everything queued was written (a stop before a drop).
  void close_now() {
    closing = true;
    heartbeat.cancel();
    stream.async_close(websocket::close_code::normal,
                       [this](beast::error_code) { mark_closed("closed by this side"); });
  }

  void arm_heartbeat() {
    heartbeat.expires_after(std::chrono::duration_cast<std::chrono::steady_clock::duration>(
        std::chrono::duration<double>(heartbeat_period_s)));
    heartbeat.async_wait([this](beast::error_code ec) {
      if (ec || closed.load() || closing) return;
      out.push_back({false, heartbeat_make()});
      if (!writing) write_next();
      arm_heartbeat();
    });
  }
};

Connection::Connection(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}

Connection::~Connection() { close(); }

std::unique_ptr<Connection> Connection::connect(const Endpoint& endpoint, double timeout_s) {
  auto impl = std::make_unique<Impl>();
  const std::string what = "cannot connect to " + endpoint.to_string();
  beast::error_code result;
  bool done = false;
  tcp::resolver resolver(impl->ioc);
  auto& stream = impl->stream;
  resolver.async_resolve(
      endpoint.host, std::to_string(endpoint.port),
      [&](beast::error_code ec, tcp::resolver::results_type results) {
        if (ec) {
          result = ec;
          done = true;
          return;
        }
        net::async_connect(stream.next_layer(), results, [&](beast::error_code ec2, const tcp::endpoint&) {
          if (ec2) {
            result = ec2;
            done = true;
            return;
          }
          stream.async_handshake(endpoint.host + ":" + std::to_string(endpoint.port), endpoint.path,
                                 [&](beast::error_code ec3) {
                                   result = ec3;
                                   done = true;
                                 });
        });
      });
  impl->ioc.run_for(std::chrono::duration_cast<std::chrono::steady_clock::duration>(
      std::chrono::duration<double>(timeout_s)));
  if (!done) {
    resolver.cancel();
    beast::error_code ignored;
    stream.next_layer().close(ignored);
    impl->ioc.restart();
    impl->ioc.run();
    throw ConnectionClosed(what + ": no answer within " + std::to_string(timeout_s) + " s");
  }
  if (result) throw ConnectionClosed(what + ": " + result.message());
  impl->ioc.restart();
  impl->start();
  return std::unique_ptr<Connection>(new Connection(std::move(impl)));
}

void Connection::send_text(std::string text) { impl_->enqueue({false, std::move(text)}); }
void Connection::send_binary(std::string bytes) { impl_->enqueue({true, std::move(bytes)}); }

std::optional<Frame> Connection::receive(double timeout_s) {
  std::unique_lock lock(impl_->mu);
  const auto deadline = std::chrono::steady_clock::now() +
                        std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                            std::chrono::duration<double>(std::max(0.0, timeout_s)));
  impl_->cv.wait_until(lock, deadline, [&] { return !impl_->in.empty() || impl_->closed.load(); });
  if (!impl_->in.empty()) {
    Frame f = std::move(impl_->in.front());
    impl_->in.pop_front();
    return f;
  }
  if (impl_->closed.load()) throw ConnectionClosed("robot bridge: " + impl_->reason);
  return std::nullopt;
}

void Connection::set_filter(std::function<bool(const Frame&)> filter) {
  std::lock_guard lock(impl_->mu);
  impl_->filter = std::move(filter);
}

void Connection::start_heartbeat(double period_s, std::function<std::string()> make) {
  net::post(impl_->ioc, [impl = impl_.get(), period_s, make = std::move(make)]() mutable {
    impl->heartbeat_period_s = period_s;
    impl->heartbeat_make = std::move(make);
    impl->arm_heartbeat();
  });
}

double Connection::seconds_since_receive() const {
  return 1e-9 * static_cast<double>(steady_ns() - impl_->last_rx_ns.load());
}

bool Connection::is_open() const { return !impl_->closed.load(); }

std::string Connection::close_reason() const {
  std::lock_guard lock(impl_->mu);
  return impl_->closed.load() ? impl_->reason : std::string();
}

std::string Connection::peer() const { return impl_->peer; }

void Connection::close() {
  if (!impl_ || !impl_->thread.joinable()) return;
  if (!impl_->closed.load()) {
    net::post(impl_->ioc, [impl = impl_.get()] {
      if (impl->closed.load()) return;
      if (impl->writing) {
        impl->closing = true;  // the write's completion closes
        impl->heartbeat.cancel();
        return;
      }
      impl->close_now();
    });
    std::unique_lock lock(impl_->mu);
    impl_->cv.wait_for(lock, std::chrono::milliseconds(500), [&] { return impl_->closed.load(); });
  }
  impl_->ioc.stop();
  impl_->thread.join();
  std::lock_guard lock(impl_->mu);
  if (!impl_->closed.exchange(true)) impl_->reason = "closed by this side";
}

struct Listener::Impl {
  net::io_context ioc;
  tcp::acceptor acceptor{ioc};
  Endpoint endpoint;
};

Listener::Listener(const Endpoint& endpoint) : impl_(std::make_unique<Impl>()) {
  impl_->endpoint = endpoint;
  const std::string what =
      "cannot listen on " + endpoint.host + ":" + std::to_string(endpoint.port);
  beast::error_code ec;
  tcp::resolver resolver(impl_->ioc);
  const auto results = resolver.resolve(endpoint.host, std::to_string(endpoint.port),
                                        tcp::resolver::passive, ec);
  if (ec || results.empty()) throw std::runtime_error(what + ": " + (ec ? ec.message() : "no address"));
  const tcp::endpoint ep = *results.begin();
  auto& a = impl_->acceptor;
  if (a.open(ep.protocol(), ec); ec) throw std::runtime_error(what + ": " + ec.message());
  a.set_option(net::socket_base::reuse_address(true), ec);
  if (a.bind(ep, ec); ec) throw std::runtime_error(what + ": " + ec.message());
  if (a.listen(net::socket_base::max_listen_connections, ec); ec)
    throw std::runtime_error(what + ": " + ec.message());
  a.non_blocking(true, ec);
}

Listener::~Listener() = default;

std::uint16_t Listener::port() const { return impl_->acceptor.local_endpoint().port(); }

std::unique_ptr<Connection> Listener::accept(double timeout_s) {
  const int ms = static_cast<int>(std::max(0.0, timeout_s) * 1000.0);
  if (!interrupt::wait_readable(impl_->acceptor.native_handle(), ms)) return nullptr;
  auto impl = std::make_unique<Connection::Impl>();
  beast::error_code ec;
  impl_->acceptor.accept(impl->stream.next_layer(), ec);
  if (ec) return nullptr;
  bool done = false;
  beast::error_code result;
  impl->stream.async_accept([&](beast::error_code e) {
    result = e;
    done = true;
  });
  impl->ioc.run_for(std::chrono::seconds(5));
  if (!done) {
    beast::error_code ignored;
    impl->stream.next_layer().close(ignored);
    impl->ioc.restart();
    impl->ioc.run();
    return nullptr;
  }
  if (result) return nullptr;
  impl->ioc.restart();
  impl->start();
  return std::unique_ptr<Connection>(new Connection(std::move(impl)));
}

}  // namespace gptpolicy::robot::bridge
