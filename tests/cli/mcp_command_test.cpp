// `gptpolicy mcp` through the real binary and a loopback MCP client on its stdin and stdout:
// the handshake, tools and prompts, a scripted T-shape episode played to success through
// tools/call, and malformed messages and a disconnect mid-motion ending with a finished record.
#include <fcntl.h>
#include <gtest/gtest.h>
#include <httplib.h>
#include <poll.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <regex>
#include <string>
#include <thread>
#include <vector>

#include "support/run_binary.hpp"
#include "support/temp_dir.hpp"

namespace {

namespace fs = std::filesystem;
using nlohmann::json;

fs::path fresh(const std::string& name) { return gptpolicy::test::fresh_temp_dir("mcp_" + name); }

json read_json(const fs::path& p) {
  std::ifstream in(p);
  return json::parse(in);
}

// The exit status of a child, or -1 when it has not ended within 120 s.
int wait_for_exit(pid_t pid, bool& reaped) {
  for (int i = 0; i < 1200; ++i) {
    int status = 0;
    if (::waitpid(pid, &status, WNOHANG) == pid) {
      reaped = true;
      return WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
    }
    ::usleep(100000);
  }
  return -1;
}

// The server as a child process; this test is its MCP client.
class Client {
 public:
  explicit Client(const std::vector<std::string>& args) {
    int in[2], out[2];
    if (::pipe(in) != 0 || ::pipe(out) != 0) throw std::runtime_error("pipe");
    pid_ = ::fork();
    if (pid_ == 0) {
      ::dup2(in[0], 0);
      ::dup2(out[1], 1);
      const int devnull = ::open("/dev/null", O_WRONLY);
      ::dup2(devnull, 2);
      ::close(in[1]);
      ::close(out[0]);
      std::vector<char*> argv;
      std::vector<std::string> all = {GPTPOLICY_BINARY, "mcp"};
      all.insert(all.end(), args.begin(), args.end());
      for (auto& a : all) argv.push_back(a.data());
      argv.push_back(nullptr);
      ::execv(argv[0], argv.data());
      ::_exit(127);
    }
    ::close(in[0]);
    ::close(out[1]);
    to_ = in[1];
    from_ = out[0];
  }
  ~Client() {
    close_input();
    if (from_ >= 0) ::close(from_);
    if (pid_ > 0 && !reaped_) {
      ::kill(pid_, SIGKILL);
      ::waitpid(pid_, nullptr, 0);
    }
  }
  void send_raw(const std::string& line) {
    const std::string l = line + "\n";
    size_t off = 0;
    while (off < l.size()) {
      const ssize_t n = ::write(to_, l.data() + off, l.size() - off);
      if (n <= 0) throw std::runtime_error("the server closed its stdin");
      off += static_cast<size_t>(n);
    }
  }
  void send(const json& m) { send_raw(m.dump()); }
  //! The next message from the server, or null after 120 s or at its end.
  json read() {
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(120);
    for (;;) {
      if (const auto nl = buffer_.find('\n'); nl != std::string::npos) {
        const std::string line = buffer_.substr(0, nl);
        buffer_.erase(0, nl + 1);
        return json::parse(line);  // the server writes one JSON message per line, nothing else
      }
      const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(
          deadline - std::chrono::steady_clock::now());
      if (left.count() <= 0) return nullptr;
      pollfd p{from_, POLLIN, 0};
      if (::poll(&p, 1, static_cast<int>(left.count())) <= 0) return nullptr;
      char chunk[65536];
      const ssize_t n = ::read(from_, chunk, sizeof chunk);
      if (n <= 0) return nullptr;
      buffer_.append(chunk, static_cast<size_t>(n));
    }
  }
  json request(const std::string& method, json params = json::object()) {
    const int id = next_id_++;
    send({{"jsonrpc", "2.0"}, {"id", id}, {"method", method}, {"params", params}});
    const json r = read();
    EXPECT_EQ(r.value("id", json()), id) << r.dump();
    return r;
  }
  json call(const std::string& tool, const json& arguments) {
    return request("tools/call", {{"name", tool}, {"arguments", arguments}});
  }
  void close_input() {
    if (to_ >= 0) ::close(to_);
    to_ = -1;
  }
  void signal(int sig) { ::kill(pid_, sig); }
  //! Gone: both pipes closed, as a client process that exits.
  void disconnect() {
    close_input();
    if (from_ >= 0) ::close(from_);
    from_ = -1;
  }
  //! The exit status, or -1 when it has not ended within 120 s.
  int wait() { return wait_for_exit(pid_, reaped_); }

 private:
  pid_t pid_ = -1;
  int to_ = -1, from_ = -1;
  std::string buffer_;
  int next_id_ = 1;
  bool reaped_ = false;
};

// The calls the scripted oracle makes on arrange_t_shape seed 0, from a `run` of it (the
// simulation is deterministic, so the same calls through MCP build the same T).
const std::vector<json>& scripted_calls() {
  static const std::vector<json> calls = [] {
    const auto dir = fresh("reference_run");
    const std::string cmd = std::string(GPTPOLICY_BINARY) +
                            " run --task arrange_t_shape --seed 0 --policy scripted --video-fps 0 "
                            "--out " +
                            dir.string() + " > /dev/null 2>&1";
    EXPECT_EQ(WEXITSTATUS(std::system(cmd.c_str())), 0);
    std::vector<json> out;
    std::ifstream in(dir / "events.jsonl");
    std::string line;
    while (std::getline(in, line)) {
      const json e = json::parse(line, nullptr, false);
      if (e.is_object() && e.value("type", "") == "decision" && e.contains("request"))
        out.push_back(e["request"]);
    }
    fs::remove_all(dir);
    return out;
  }();
  return calls;
}

void introduce(Client& c) {
  const json init =
      c.request("initialize", {{"protocolVersion", "2025-11-25"},
                               {"capabilities", json::object()},
                               {"clientInfo", {{"name", "test-client"}, {"version", "1.0"}}}});
  ASSERT_EQ(init["result"]["protocolVersion"], "2025-11-25") << init.dump();
  c.send({{"jsonrpc", "2.0"}, {"method", "notifications/initialized"}});
}

TEST(McpCommand, AnAgentDrivesARobotServerThroughTheBridge) {
  // `sim serve` in the background; `gptpolicy mcp --robot-url` between it and the client.
  const auto& calls = scripted_calls();
  const auto out = fresh("bridge_episode");
  const auto url_file = fs::path(out.string() + ".url");
  fs::remove(url_file);
  gptpolicy::testing::run_command("(timeout 300 " + std::string(GPTPOLICY_BINARY) +
                                  " sim serve --task arrange_t_shape --seed 0 --listen 127.0.0.1:0 "
                                  "--sessions 1 > " + url_file.string() + " 2>/dev/null &)");
  std::string url;
  for (int i = 0; i < 600 && url.empty(); ++i) {
    std::ifstream in(url_file);
    std::getline(in, url);
    if (url.empty()) std::this_thread::sleep_for(std::chrono::milliseconds(100));
  }
  ASSERT_FALSE(url.empty()) << "sim serve did not start";
  Client c({"--robot-url", url, "--video-fps", "0", "--out", out.string()});
  introduce(c);
  json last;
  for (const auto& call : calls) {
    last = c.call(call["name"], call["arguments"]);
    ASSERT_TRUE(last.contains("result")) << call.dump() << " -> " << last.dump();
  }
  c.close_input();
  EXPECT_EQ(c.wait(), 0);
  const json status = read_json(out / "status.json");
  EXPECT_EQ(status["outcome"], "success") << status.dump();
  EXPECT_EQ(status["outcome_source"], "simulator");
  EXPECT_EQ(status["decisions"], calls.size());
  const json config = read_json(out / "config.json");
  EXPECT_EQ(config["robot_url"], url);
  EXPECT_EQ(config["robot_server"]["server"], "gptpolicy sim serve");
  EXPECT_EQ(config["policy"], "mcp");
}

TEST(McpCommand, PlaysTheScriptedTShapeEpisodeToSuccessThroughToolCalls) {
  const auto& calls = scripted_calls();
  ASSERT_GT(calls.size(), 10u);
  const auto out = fresh("episode");
  Client c({"--task", "arrange_t_shape", "--seed", "0", "--video-fps", "0", "--out", out.string()});
  introduce(c);
  const json tools = c.request("tools/list")["result"]["tools"];
  std::vector<std::string> names;
  for (const auto& t : tools) names.push_back(t["name"]);
  EXPECT_EQ(names,
            (std::vector<std::string>{"move_to", "move_eef_chunk", "set_gripper", "check_path",
                                      "locate_point", "done", "give_up", "observe"}))
      << tools.dump();
  EXPECT_EQ(c.request("prompts/list")["result"]["prompts"][0]["name"], "gptpolicy");
  const json prompt = c.request("prompts/get", {{"name", "gptpolicy"}})["result"];
  EXPECT_NE(prompt["messages"][0]["content"]["text"].get<std::string>().find("T"),
            std::string::npos);
  // observe: the envelope and three live JPEG images, not a decision.
  const json seen = c.call("observe", json::object())["result"];
  int images = 0;
  for (const auto& part : seen["content"])
    if (part["type"] == "image") {
      ++images;
      EXPECT_EQ(part["mimeType"], "image/jpeg");
      EXPECT_EQ(part["data"].get<std::string>().substr(0, 4), "/9j/");  // base64 of FF D8 FF
    }
  EXPECT_EQ(images, 3);
  json last;
  for (const auto& call : calls) {
    last = c.call(call["name"], call["arguments"]);
    ASSERT_TRUE(last.contains("result")) << call.dump() << " -> " << last.dump();
    EXPECT_FALSE(last["result"]["isError"].get<bool>()) << call.dump() << " -> " << last.dump();
  }
  EXPECT_EQ(calls.back()["name"], "done");
  EXPECT_NE(last.dump().find("The episode has ended: done"), std::string::npos) << last.dump();
  // The episode is over: motion is refused as a JSON-RPC error, observe still answers.
  const json late = c.call(calls.front()["name"], calls.front()["arguments"]);
  EXPECT_EQ(late["error"]["code"], -32600) << late.dump();
  EXPECT_TRUE(c.call("observe", json::object()).contains("result"));
  c.close_input();
  EXPECT_EQ(c.wait(), 0);
  const json status = read_json(out / "status.json");
  EXPECT_EQ(status["model_outcome"], "done");
  EXPECT_EQ(status["outcome"], "success") << status.dump();
  EXPECT_EQ(status["decisions"], calls.size());
  const json config = read_json(out / "config.json");
  EXPECT_EQ(config["policy"], "mcp");
  EXPECT_EQ(config["mcp"]["name"], "test-client");
  EXPECT_EQ(config["mcp"]["version"], "1.0");
  EXPECT_EQ(config["mcp"]["transport"], "stdio");
  EXPECT_TRUE(fs::exists(out / "viewer.html"));
  fs::remove_all(out);
}

TEST(McpCommand, MalformedMessagesAreErrorsAndADisconnectMidMotionFinishesTheRecord) {
  const auto& calls = scripted_calls();
  ASSERT_FALSE(calls.empty());
  const auto out = fresh("disconnect");
  Client c({"--task", "arrange_t_shape", "--seed", "0", "--video-fps", "0", "--out", out.string()});
  const auto error_code = [&](const std::string& raw) {
    c.send_raw(raw);
    const json r = c.read();
    return r.contains("error") ? r["error"].value("code", 0) : 0;
  };
  EXPECT_EQ(error_code("{"), -32700);
  EXPECT_EQ(error_code(R"([{"jsonrpc": "2.0", "id": 1, "method": "ping"}])"), -32600);
  EXPECT_EQ(error_code(std::string(5 << 20, 'x')), -32600);
  introduce(c);
  EXPECT_EQ(c.request("no/such/method")["error"]["code"], -32601);
  EXPECT_EQ(c.call("teleport", json::object())["error"]["code"], -32602);
  // A refused call is a tool result with isError and the reason, not a protocol error.
  const json refused = c.call("move_to", {{"note", "no target"}});
  ASSERT_TRUE(refused.contains("result")) << refused.dump();
  EXPECT_TRUE(refused["result"]["isError"].get<bool>());
  EXPECT_NE(refused.dump().find("missing_field"), std::string::npos) << refused.dump();
  EXPECT_TRUE(c.request("ping").contains("result"));
  // The first motion of the scripted episode, and gone before its answer.
  const json first = calls.front();
  ASSERT_TRUE(first["name"] == "move_to" || first["name"] == "move_eef_chunk") << first.dump();
  c.send({{"jsonrpc", "2.0"},
          {"id", 99},
          {"method", "tools/call"},
          {"params", {{"name", first["name"]}, {"arguments", first["arguments"]}}}});
  c.disconnect();
  EXPECT_EQ(c.wait(), 0);
  const json status = read_json(out / "status.json");
  EXPECT_EQ(status["model_outcome"], "disconnected") << status.dump();
  EXPECT_EQ(status["decisions"], 2);
  // The move was planned, checked and executed before the disconnect was seen.
  int executed = 0;
  std::ifstream events(out / "events.jsonl");
  std::string line;
  while (std::getline(events, line)) {
    const json e = json::parse(line, nullptr, false);
    if (e.is_object() && e.value("type", "") == "tool_result" &&
        e["result"].value("status", "") == "executed")
      ++executed;
  }
  EXPECT_EQ(executed, 1);
  fs::remove_all(out);
}

TEST(McpCommand, SigtermEndsTheEpisodeAsInterruptedWithAFinishedRecord) {
  const auto& calls = scripted_calls();
  ASSERT_GT(calls.size(), 2u);
  const auto out = fresh("sigterm");
  Client c({"--task", "arrange_t_shape", "--seed", "0", "--video-fps", "2", "--out", out.string()});
  introduce(c);
  ASSERT_TRUE(c.call(calls[0]["name"], calls[0]["arguments"]).contains("result"));
  // As a client does when it quits: stdin closed, then SIGTERM, while the server waits.
  c.close_input();
  c.signal(SIGTERM);
  EXPECT_EQ(c.wait(), 0);
  const json status = read_json(out / "status.json");
  EXPECT_TRUE(status["model_outcome"] == "interrupted" || status["model_outcome"] == "disconnected")
      << status.dump();
  EXPECT_EQ(status["decisions"], 1);
  EXPECT_TRUE(fs::exists(out / "viewer.html"));
  EXPECT_TRUE(fs::exists(out / "video" / "top.mp4")) << "the videos are encoded before exit";
  fs::remove_all(out);
}

TEST(McpCommand, AClientThatLeavesBeforeIntroducingItselfLeavesNoRunDirectory) {
  const auto out = fresh("no_client");
  Client c({"--task", "arrange_t_shape", "--seed", "0", "--out", out.string()});
  c.close_input();
  EXPECT_EQ(c.wait(), 0);
  EXPECT_FALSE(fs::exists(out));
  // A bad flag is refused before anything, as for run.
  const std::string bad = std::string(GPTPOLICY_BINARY) + " mcp --task juggle --out " +
                          out.string() + " < /dev/null > /dev/null 2>&1";
  EXPECT_EQ(WEXITSTATUS(std::system(bad.c_str())), 2);
  EXPECT_FALSE(fs::exists(out));
  const std::string label = std::string(GPTPOLICY_BINARY) + " mcp --label human --out " +
                            out.string() + " < /dev/null > /dev/null 2>&1";
  EXPECT_NE(WEXITSTATUS(std::system(label.c_str())), 0);
  EXPECT_FALSE(fs::exists(out));
}

// The server on Streamable HTTP, started with stderr to a file to learn its port.
class HttpServer {
 public:
  explicit HttpServer(std::vector<std::string> args) : log_(fresh("http_log.txt")) {
    pid_ = ::fork();
    if (pid_ == 0) {
      const int devnull = ::open("/dev/null", O_RDWR);
      ::dup2(devnull, 0);
      ::dup2(devnull, 1);
      const int err = ::open(log_.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0600);
      ::dup2(err, 2);
      std::vector<std::string> all = {GPTPOLICY_BINARY, "mcp"};
      all.insert(all.end(), args.begin(), args.end());
      std::vector<char*> argv;
      for (auto& a : all) argv.push_back(a.data());
      argv.push_back(nullptr);
      ::execv(argv[0], argv.data());
      ::_exit(127);
    }
    const std::regex listening("listening on http://127\\.0\\.0\\.1:([0-9]+)/mcp");
    for (int i = 0; i < 600 && port_ == 0; ++i) {
      std::ifstream in(log_);
      const std::string text((std::istreambuf_iterator<char>(in)), {});
      std::smatch m;
      if (std::regex_search(text, m, listening))
        port_ = std::stoi(m[1]);
      else
        ::usleep(100000);
    }
  }
  ~HttpServer() {
    if (!reaped_) {
      ::kill(pid_, SIGKILL);
      ::waitpid(pid_, nullptr, 0);
    }
    fs::remove(log_);
  }
  int port() const { return port_; }
  int wait() { return wait_for_exit(pid_, reaped_); }

 private:
  fs::path log_;
  pid_t pid_ = -1;
  int port_ = 0;
  bool reaped_ = false;
};

TEST(McpCommand, PlaysTheEpisodeOverStreamableHttp) {
  const auto& calls = scripted_calls();
  ASSERT_GT(calls.size(), 10u);
  const auto out = fresh("http_episode");
  HttpServer server({"--listen", "127.0.0.1:0", "--task", "arrange_t_shape", "--seed", "0",
                     "--video-fps", "0", "--out", out.string()});
  ASSERT_GT(server.port(), 0);
  httplib::Client http("127.0.0.1", server.port());
  http.set_read_timeout(120, 0);
  int id = 0;
  const auto post = [&](const json& message, int want_status = 200) {
    const auto r = http.Post("/mcp", {{"Accept", "application/json, text/event-stream"}},
                             message.dump(), "application/json");
    EXPECT_TRUE(r);
    if (!r) return json();
    EXPECT_EQ(r->status, want_status) << message.dump() << " -> " << r->body;
    return r->body.empty() ? json() : json::parse(r->body, nullptr, false);
  };
  const auto rpc = [&](const std::string& method, json params) {
    return post({{"jsonrpc", "2.0"}, {"id", ++id}, {"method", method}, {"params", params}});
  };
  const json init =
      rpc("initialize", {{"protocolVersion", "2025-06-18"},
                         {"capabilities", json::object()},
                         {"clientInfo", {{"name", "http-client"}, {"version", "2"}}}});
  EXPECT_EQ(init["result"]["protocolVersion"], "2025-06-18");
  post({{"jsonrpc", "2.0"}, {"method", "notifications/initialized"}}, 202);
  // Not JSON: 400 with the parse error; GET offers no stream.
  const auto bad = http.Post("/mcp", "{", "application/json");
  ASSERT_TRUE(bad);
  EXPECT_EQ(bad->status, 400);
  EXPECT_EQ(json::parse(bad->body)["error"]["code"], -32700);
  const auto get = http.Get("/mcp");
  ASSERT_TRUE(get);
  EXPECT_EQ(get->status, 405);
  EXPECT_EQ(rpc("tools/list", json::object())["result"]["tools"].size(), 8u);
  json last;
  for (const auto& call : calls) {
    last = rpc("tools/call", {{"name", call["name"]}, {"arguments", call["arguments"]}});
    ASSERT_TRUE(last.contains("result")) << call.dump() << " -> " << last.dump();
    EXPECT_FALSE(last["result"]["isError"].get<bool>()) << last.dump();
  }
  EXPECT_NE(last.dump().find("The episode has ended: done"), std::string::npos);
  const auto del = http.Delete("/mcp");
  ASSERT_TRUE(del);
  EXPECT_EQ(del->status, 204);
  EXPECT_EQ(server.wait(), 0);
  EXPECT_EQ(read_json(out / "status.json")["outcome"], "success");
  const json config = read_json(out / "config.json");
  EXPECT_EQ(config["mcp"]["transport"], "http");
  EXPECT_EQ(config["mcp"]["name"], "http-client");
  fs::remove_all(out);
}

TEST(McpCommand, HttpNeedsTheTokenWhenOneIsSetAndATokenOffLoopback) {
  const auto token = fresh("token");
  std::ofstream(token) << "s3cret-token\n";
  fs::permissions(token, fs::perms::owner_read | fs::perms::owner_write);
  const auto out = fresh("http_token");
  HttpServer server({"--listen", "127.0.0.1:0", "--token-file", token.string(), "--task",
                     "arrange_t_shape", "--video-fps", "0", "--out", out.string()});
  ASSERT_GT(server.port(), 0);
  httplib::Client http("127.0.0.1", server.port());
  const json ping = {{"jsonrpc", "2.0"}, {"id", 1}, {"method", "ping"}};
  const auto without = http.Post("/mcp", ping.dump(), "application/json");
  ASSERT_TRUE(without);
  EXPECT_EQ(without->status, 401);
  const auto wrong =
      http.Post("/mcp", {{"Authorization", "Bearer nope"}}, ping.dump(), "application/json");
  ASSERT_TRUE(wrong);
  EXPECT_EQ(wrong->status, 401);
  const auto foreign = http.Post(
      "/mcp", {{"Authorization", "Bearer s3cret-token"}, {"Origin", "http://evil.example"}},
      ping.dump(), "application/json");
  ASSERT_TRUE(foreign);
  EXPECT_EQ(foreign->status, 403);
  const auto with = http.Post("/mcp", {{"Authorization", "Bearer s3cret-token"}}, ping.dump(),
                              "application/json");
  ASSERT_TRUE(with);
  EXPECT_EQ(with->status, 200) << with->body;
  // Leaving before introducing itself: no run directory.
  const auto del = http.Delete("/mcp", {{"Authorization", "Bearer s3cret-token"}});
  ASSERT_TRUE(del);
  EXPECT_EQ(server.wait(), 0);
  EXPECT_FALSE(fs::exists(out));
  // Off loopback without a token, or a malformed address: refused before anything.
  for (const std::string bad : {"0.0.0.0:8765", "localhost", "127.0.0.1:99999"}) {
    const std::string cmd = std::string(GPTPOLICY_BINARY) + " mcp --listen " + bad + " --out " +
                            out.string() + " < /dev/null > /dev/null 2>&1";
    EXPECT_EQ(WEXITSTATUS(std::system(cmd.c_str())), 2) << bad;
    EXPECT_FALSE(fs::exists(out)) << bad;
  }
  fs::remove(token);
}

}  // namespace
