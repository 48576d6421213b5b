// The transport: addresses, the loopback rule, token files, and frames over a real loopback
// WebSocket in both directions (text, binary, heartbeats taken by the filter, a peer that goes).
#include "gptpolicy/robot/bridge/connection.hpp"

#include <gtest/gtest.h>
#include <sys/stat.h>

#include <fstream>
#include <thread>

#include "support/temp_dir.hpp"

namespace gptpolicy::robot::bridge {
namespace {

TEST(BridgeAddress, RobotUrlsAndListenAddressesParseOrSayWhy) {
  const Endpoint e = parse_robot_url("ws://192.168.1.20:9000/robot");
  EXPECT_EQ(e.host, "192.168.1.20");
  EXPECT_EQ(e.port, 9000);
  EXPECT_EQ(e.path, "/robot");
  EXPECT_EQ(parse_robot_url("ws://localhost").port, kDefaultPort);
  EXPECT_EQ(parse_robot_url("ws://[::1]:8000").host, "::1");
  EXPECT_EQ(parse_robot_url("ws://[::1]:8000").to_string(), "ws://[::1]:8000/");
  for (const char* bad : {"http://a:1", "ws://:80", "ws://a:99999", "ws://a:x", "ws://a b:1",
                          "ws://a:0", "ws://h:1/p?q"})
    EXPECT_THROW(parse_robot_url(bad), std::invalid_argument) << bad;
  EXPECT_EQ(parse_listen_address(":0").host, "127.0.0.1");
  EXPECT_EQ(parse_listen_address("0.0.0.0:8000").port, 8000);
  EXPECT_EQ(parse_listen_address("127.0.0.1").port, kDefaultPort);
  EXPECT_THROW(parse_listen_address("1.2.3.4:abc"), std::invalid_argument);
  EXPECT_TRUE(is_loopback_host("127.0.0.1"));
  EXPECT_TRUE(is_loopback_host("127.8.0.1"));
  EXPECT_TRUE(is_loopback_host("::1"));
  EXPECT_TRUE(is_loopback_host("localhost"));
  EXPECT_FALSE(is_loopback_host("0.0.0.0"));
  EXPECT_FALSE(is_loopback_host("192.168.1.2"));
  EXPECT_FALSE(is_loopback_host("robot.lab"));
}

TEST(BridgeToken, OnlyAPrivateFileWithALongPrintableTokenIsRead) {
  const auto dir = test::fresh_temp_dir("bridge_token");
  std::filesystem::create_directories(dir);
  const auto write = [&](const std::string& name, const std::string& text, mode_t mode) {
    const auto p = dir / name;
    std::ofstream(p) << text;
    ::chmod(p.c_str(), mode);
    return p;
  };
  EXPECT_EQ(read_token_file(write("good", "0123456789abcdef-token\n", 0600)), "0123456789abcdef-token");
  const auto refused = [&](const std::filesystem::path& p, const std::string& why) {
    try {
      read_token_file(p);
      ADD_FAILURE() << p << " was read";
    } catch (const std::runtime_error& e) {
      EXPECT_NE(std::string(e.what()).find(why), std::string::npos) << e.what();
    }
  };
  refused(write("open", "0123456789abcdef-token\n", 0644), "readable by others");
  refused(write("short", "abc\n", 0600), "at least 16");
  refused(write("empty", "", 0600), "empty");
  refused(write("space", "0123456789 abcdef-token\n", 0600), "printable");
  refused(dir / "missing", "cannot be read");
  EXPECT_TRUE(tokens_equal("0123456789abcdef", "0123456789abcdef"));
  EXPECT_FALSE(tokens_equal("0123456789abcdeF", "0123456789abcdef"));
  EXPECT_FALSE(tokens_equal("0123456789abcdef0", "0123456789abcdef"));
  EXPECT_FALSE(tokens_equal("", ""));
  std::filesystem::remove_all(dir);
}

TEST(BridgeConnection, FramesGoBothWaysInOrderAndAClosedPeerIsReported) {
  Listener listener(parse_listen_address("127.0.0.1:0"));
  std::unique_ptr<Connection> server;
  std::thread accept([&] { server = listener.accept(5.0); });
  auto client = Connection::connect(parse_robot_url("ws://127.0.0.1:" + std::to_string(listener.port())), 5.0);
  accept.join();
  ASSERT_TRUE(server);
  // The filter takes heartbeats before they are queued.
  std::atomic<int> beats{0};
  server->set_filter([&](const Frame& f) {
    if (f.data == "beat") return ++beats, true;
    return false;
  });
  client->start_heartbeat(0.02, [] { return std::string("beat"); });
  for (int i = 0; i < 50; ++i) client->send_text("m" + std::to_string(i));
  std::string blob(3 << 20, '\0');
  for (size_t i = 0; i < blob.size(); ++i) blob[i] = static_cast<char>(i * 7);
  client->send_binary(blob);
  for (int i = 0; i < 50; ++i) {
    auto f = server->receive(5.0);
    ASSERT_TRUE(f);
    EXPECT_FALSE(f->binary);
    EXPECT_EQ(f->data, "m" + std::to_string(i));
  }
  auto b = server->receive(5.0);
  ASSERT_TRUE(b);
  EXPECT_TRUE(b->binary);
  EXPECT_EQ(b->data, blob);
  std::this_thread::sleep_for(std::chrono::milliseconds(150));
  EXPECT_GE(beats.load(), 2);
  EXPECT_LT(server->seconds_since_receive(), 1.0);
  EXPECT_FALSE(server->receive(0.05)) << "heartbeats are not queued";
  server->send_text("reply");
  EXPECT_EQ(client->receive(5.0)->data, "reply");
  client->close();
  EXPECT_THROW(
      {
        for (int i = 0; i < 100; ++i) server->receive(0.05);
      },
      ConnectionClosed);
  EXPECT_FALSE(server->is_open());
  EXPECT_NE(server->close_reason().find("closed"), std::string::npos) << server->close_reason();
  EXPECT_THROW(server->send_text("x"), ConnectionClosed);
}

TEST(BridgeConnection, NobodyListeningIsAClearErrorWithinTheTimeout) {
  std::uint16_t port = 0;
  {
    Listener l(parse_listen_address("127.0.0.1:0"));
    port = l.port();
  }
  try {
    Connection::connect(parse_robot_url("ws://127.0.0.1:" + std::to_string(port)), 2.0);
    FAIL() << "connected to a closed port";
  } catch (const ConnectionClosed& e) {
    EXPECT_NE(std::string(e.what()).find("cannot connect to ws://127.0.0.1:"), std::string::npos)
        << e.what();
  }
  // A TCP peer that never answers the WebSocket handshake.
  Listener silent(parse_listen_address("127.0.0.1:0"));
  const auto t0 = std::chrono::steady_clock::now();
  EXPECT_THROW(Connection::connect(parse_robot_url("ws://127.0.0.1:" + std::to_string(silent.port())), 0.3),
               ConnectionClosed);
  EXPECT_LT(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(), 5.0);
}

TEST(BridgeConnection, ListeningOnABusyPortSaysSo) {
  Listener a(parse_listen_address("127.0.0.1:0"));
  try {
    Listener b(parse_listen_address("127.0.0.1:" + std::to_string(a.port())));
    FAIL() << "bound twice";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("cannot listen on 127.0.0.1:"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace gptpolicy::robot::bridge
