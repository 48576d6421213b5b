// `gptpolicy mcp`: one episode served to an MCP client (a command-line agent) over stdio or
// Streamable HTTP, and recorded as `run` records it. With stdio, stdout is the protocol
// channel: everything else goes to stderr.
#include <unistd.h>

#include <csignal>
#include <iostream>
#include <memory>

#include "gptpolicy/agent/outcome.hpp"
#include "gptpolicy/cli/commands.hpp"
#include "gptpolicy/cli/episode_command.hpp"
#include "gptpolicy/interrupt.hpp"
#include "gptpolicy/mcp/episode_server.hpp"
#include "gptpolicy/mcp/http_channel.hpp"
#include "gptpolicy/mcp/stdio_channel.hpp"
#include "gptpolicy/providers/model_api.hpp"

namespace gptpolicy::cli {
namespace {

using nlohmann::json;

struct McpOptions {
  std::string listen;  //!< HOST:PORT for Streamable HTTP; empty: stdio
  std::string token_file;
};

// The server's parts, alive for the whole command (the server answers after the record ends).
struct McpParts {
  std::optional<mcp::HttpOptions> http;
  std::unique_ptr<mcp::Channel> channel;
  mcp::HttpChannel* http_channel = nullptr;
  std::unique_ptr<mcp::Session> session;
  std::unique_ptr<mcp::EpisodeServer> server;
};

// HOST:PORT, [IPv6]:PORT; checked before anything runs.
mcp::HttpOptions parse_listen(const McpOptions& o) {
  mcp::HttpOptions h;
  const auto colon = o.listen.rfind(':');
  if (colon == std::string::npos || colon == 0 || colon + 1 == o.listen.size())
    throw agent::ConfigError("--listen", "expected HOST:PORT (for example 127.0.0.1:8765)");
  h.host = o.listen.substr(0, colon);
  if (h.host.size() > 2 && h.host.front() == '[' && h.host.back() == ']')
    h.host = h.host.substr(1, h.host.size() - 2);
  const std::string port = o.listen.substr(colon + 1);
  if (port.size() > 5 || port.find_first_not_of("0123456789") != std::string::npos ||
      std::stoi(port) > 65535)
    throw agent::ConfigError("--listen", "the port must be a number from 0 to 65535");
  h.port = std::stoi(port);
  if (!o.token_file.empty()) {
    try {
      h.token = providers::read_key_file(o.token_file);
    } catch (const std::exception& e) {
      throw agent::ConfigError("--token-file", e.what());
    }
  }
  if (!mcp::is_loopback(h.host) && h.token.empty())
    throw agent::ConfigError("--listen", h.host +
                                             " is not loopback: name a token with --token-file "
                                             "(clients send it as a bearer token)");
  return h;
}

bool prepare(McpParts& parts, agent::EpisodeSetup& setup) {
  const json protocol = setup.protocol_json();
  mcp::ServerContent content;
  content.instruction = setup.config().instruction;
  content.system_prompt = protocol.value("system", "");
  content.references = setup.options().references;
  content.prior_turns = setup.options().prior_turns;
  content.tools = protocol.value("tools", json::array());
  content.server_version = GPTPOLICY_VERSION;
  if (parts.http) {
    auto http = std::make_unique<mcp::HttpChannel>(*parts.http);
    parts.http_channel = http.get();
    std::cerr << "gptpolicy mcp: listening on http://" << parts.http->host << ":" << http->port()
              << "/mcp" << std::endl;
    parts.channel = std::move(http);
  } else {
    parts.channel =
        std::make_unique<mcp::StdioChannel>(STDIN_FILENO, STDOUT_FILENO, mcp::kMaxMessageBytes);
    std::cerr << "gptpolicy mcp: serving on stdio" << std::endl;
  }
  parts.session = std::make_unique<mcp::Session>(std::move(content));
  parts.server = std::make_unique<mcp::EpisodeServer>(*parts.channel, *parts.session);
  setup.use_provider(*parts.server);
  std::cerr << "gptpolicy mcp: task " << setup.task().id() << "; waiting for the client"
            << std::endl;
  bool introduced = false;
  {
    interrupt::SigintScope sigint;
    introduced = parts.server->await_client();
  }
  if (!introduced) {
    std::cerr << "gptpolicy mcp: the client left before it introduced itself; nothing was "
                 "recorded\n";
    return false;
  }
  const auto& client = parts.session->client();
  json recorded = client.to_json();
  recorded["transport"] = parts.channel->transport();
  setup.set_mcp_client(recorded);
  std::cerr << "gptpolicy mcp: client " << client.name << " " << client.version << " (MCP "
            << client.protocol_version << "); the episode starts" << std::endl;
  return true;
}

}  // namespace

void add_mcp_command(CLI::App& app) {
  auto o = std::make_shared<agent::EpisodeConfig>();
  o->policy = "mcp";
  o->mcp_server = true;
  auto m = std::make_shared<McpOptions>();
  auto* mcp = app.add_subcommand(
      "mcp",
      "Serve one episode's tools to an MCP client (Codex CLI, Claude Code, Gemini CLI, ...) over "
      "stdio or Streamable HTTP; the run is recorded as `run` records it (docs/agents.md)");
  add_episode_options(mcp, o);
  mcp->add_option("--listen", m->listen,
                  "HOST:PORT: Streamable HTTP at http://HOST:PORT/mcp instead of stdio (port 0: "
                  "any free one); an address other than loopback needs --token-file");
  mcp->add_option("--token-file", m->token_file,
                  "File (mode 0600) whose first line is the bearer token HTTP clients must send");
  mcp->callback([o, m, mcp] {
    take_server_defaults(*mcp, *o);
    auto parts = std::make_shared<McpParts>();
    if (!m->listen.empty())
      parts->http = parse_listen(*m);
    else if (!m->token_file.empty())
      throw agent::ConfigError("--token-file", "a token is for --listen (HTTP) only");
    // A client that closes its end must not kill the server with SIGPIPE, and one that stops it
    // with SIGTERM or SIGHUP (as clients do after closing stdin) gets the Ctrl+C path: the
    // episode ends as interrupted and the record is finished.
    std::signal(SIGPIPE, SIG_IGN);
    interrupt::prepare();
    struct sigaction stop {};
    stop.sa_handler = [](int) { interrupt::request(); };
    sigemptyset(&stop.sa_mask);
    ::sigaction(SIGTERM, &stop, nullptr);
    ::sigaction(SIGHUP, &stop, nullptr);
    EpisodeHooks hooks;
    hooks.summary = &std::cerr;
    hooks.prepare = [parts](agent::EpisodeSetup& setup) { return prepare(*parts, setup); };
    hooks.ended = [parts](const agent::EpisodeResult& result, const json& last_feedback) {
      parts->server->finish(last_feedback,
                            std::string(agent::to_string(result.model_outcome)) +
                                (result.message.empty() ? "" : ": " + result.message));
      if (parts->http_channel) parts->http_channel->episode_ended();
    };
    run_episode(*o, hooks);
    // The record is complete; observe and the prompts still answer until the client leaves
    // (HTTP: a DELETE, or a while without requests).
    if (parts->server && parts->channel->end() == mcp::Channel::End::open) {
      interrupt::SigintScope sigint;
      parts->server->serve_until_closed();
    }
    if (parts->server)
      std::cerr << "gptpolicy mcp: the client left; " << parts->server->protocol_errors()
                << " messages were answered with a JSON-RPC error\n";
  });
}

}  // namespace gptpolicy::cli
