#include "gptpolicy/context/keyframe_cache.hpp"

#include <openssl/evp.h>
#include <unistd.h>

#include <cmath>
#include <cstdlib>
#include <fstream>
#include <sstream>
#include <stdexcept>

namespace gptpolicy::context {
namespace {

using nlohmann::json;

// SHA-256 through OpenSSL's EVP interface (already linked for base64).
class Hasher {
 public:
  Hasher() : ctx_(EVP_MD_CTX_new()) {
    if (!ctx_ || EVP_DigestInit_ex(ctx_, EVP_sha256(), nullptr) != 1)
      throw std::runtime_error("SHA-256 is not available");
  }
  ~Hasher() { EVP_MD_CTX_free(ctx_); }
  Hasher(const Hasher&) = delete;
  Hasher& operator=(const Hasher&) = delete;
  void bytes(const char* data, std::size_t n) { EVP_DigestUpdate(ctx_, data, n); }
  std::string hex() {
    unsigned char digest[EVP_MAX_MD_SIZE];
    unsigned int n = 0;
    EVP_DigestFinal_ex(ctx_, digest, &n);
    static const char* digits = "0123456789abcdef";
    std::string out;
    for (unsigned int i = 0; i < n; ++i) {
      out += digits[digest[i] >> 4];
      out += digits[digest[i] & 15];
    }
    return out;
  }

 private:
  EVP_MD_CTX* ctx_;
};

}  // namespace

std::filesystem::path default_keyframe_cache_dir() {
  if (const char* xdg = std::getenv("XDG_CACHE_HOME"); xdg && *xdg)
    return std::filesystem::path(xdg) / "gptpolicy" / "keyframes";
  if (const char* home = std::getenv("HOME"); home && *home)
    return std::filesystem::path(home) / ".cache" / "gptpolicy" / "keyframes";
  return {};
}

std::string file_content_hash(const std::filesystem::path& file) {
  std::ifstream in(file, std::ios::binary);
  if (!in) throw std::runtime_error(file.string() + ": cannot be read");
  Hasher h;
  std::vector<char> buffer(std::size_t{1} << 20);
  while (in) {
    in.read(buffer.data(), static_cast<std::streamsize>(buffer.size()));
    const auto n = static_cast<std::size_t>(in.gcount());
    if (n) h.bytes(buffer.data(), n);
  }
  if (in.bad()) throw std::runtime_error(file.string() + ": read error");
  return h.hex();
}

std::string content_hash(std::string_view bytes) {
  Hasher h;
  h.bytes(bytes.data(), bytes.size());
  return h.hex();
}

std::string KeyframeCache::key(const json& identity) { return content_hash(identity.dump()); }

std::filesystem::path KeyframeCache::entry_path(const std::string& key) const {
  return dir_ / (key + ".json");
}

Expected<KeyframeSelection, SelectionRejection> selection_from_json(
    const json& j, const KeyframeCandidates& candidates) {
  using R = SelectionRejectionReason;
  if (!j.is_object()) return unexpected(SelectionRejection{R::wrong_type, "not an object"});
  const auto sel = j.find("selection");
  const auto times = j.find("candidate_times_s");
  if (sel == j.end() || !sel->is_object() || times == j.end() || !times->is_array())
    return unexpected(
        SelectionRejection{R::missing_field, "selection or candidate_times_s missing"});
  if (times->size() != candidates.candidates.size())
    return unexpected(SelectionRejection{R::unknown_index, "made from other candidates"});
  for (std::size_t i = 0; i < times->size(); ++i) {
    const json& t = (*times)[i];
    if (!t.is_number() || std::abs(t.get<double>() - candidates.candidates[i].t_s) > 1e-6)
      return unexpected(SelectionRejection{R::unknown_index, "made from other candidates"});
  }
  ReplyRules rules;
  for (std::size_t i = 0; i < candidates.candidates.size(); ++i)
    rules.allowed.push_back(static_cast<int>(i));
  rules.max_keyframes = 24;
  auto parsed = parse_selection_reply(sel->dump(), rules);
  if (!parsed) return parsed;
  const auto selector = sel->find("selector");
  if (selector == sel->end() || !selector->is_string())
    return unexpected(SelectionRejection{R::missing_field, "selector missing"});
  parsed->selector = selector->get<std::string>();
  return parsed;
}

std::optional<KeyframeSelection> KeyframeCache::load(const std::string& key,
                                                     const KeyframeCandidates& candidates,
                                                     std::vector<std::string>& warnings) const {
  if (dir_.empty()) return std::nullopt;
  const auto path = entry_path(key);
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec)) return std::nullopt;
  std::ifstream in(path, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  const json j = json::parse(ss.str(), nullptr, false);
  auto selection = selection_from_json(j, candidates);
  if (!selection) {
    warnings.push_back("keyframe cache entry " + path.string() + " ignored (" +
                       to_string(selection.error().reason) + ": " + selection.error().message +
                       "); selecting again");
    return std::nullopt;
  }
  return std::move(selection).value();
}

void KeyframeCache::store(const std::string& key, const KeyframeSelection& selection,
                          const KeyframeCandidates& candidates,
                          std::vector<std::string>& warnings) const {
  if (dir_.empty()) return;
  json times = json::array();
  for (const auto& c : candidates.candidates) times.push_back(c.t_s);
  const json entry = {
      {"version", 1}, {"selection", to_json(selection)}, {"candidate_times_s", times}};
  const auto path = entry_path(key);
  const auto tmp = dir_ / (key + ".tmp-" + std::to_string(::getpid()));
  std::error_code ec;
  std::filesystem::create_directories(dir_, ec);
  {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    out << entry.dump(1) << "\n";
    out.flush();
    if (!out) {
      warnings.push_back("keyframe cache " + dir_.string() + " not written: cannot write " +
                         tmp.string());
      std::filesystem::remove(tmp, ec);
      return;
    }
  }
  std::filesystem::rename(tmp, path, ec);
  if (ec) {
    warnings.push_back("keyframe cache entry " + path.string() + " not written: " + ec.message());
    std::filesystem::remove(tmp, ec);
  }
}

}  // namespace gptpolicy::context
