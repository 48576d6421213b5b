#include "gptpolicy/context/task_input.hpp"

#include <fstream>
#include <nlohmann/json.hpp>
#include <set>

#include "gptpolicy/bounded_read.hpp"

namespace gptpolicy::context {
namespace {

using nlohmann::json;
namespace fs = std::filesystem;

constexpr std::size_t kMaxPathBytes = 4096;

class Parser {
 public:
  explicit Parser(fs::path file) : file_(std::move(file)), base_(file_.parent_path()) {}

  [[noreturn]] void fail(const std::string& entry, const std::string& why) const {
    throw TaskInputError(file_, entry, why);
  }

  void only_keys(const json& obj, const std::string& entry,
                 const std::set<std::string>& keys) const {
    for (const auto& [k, v] : obj.items())
      if (!keys.count(k)) {
        std::string allowed;
        for (const auto& a : keys) allowed += (allowed.empty() ? "" : ", ") + a;
        fail(entry.empty() ? k : entry + "." + k, "unknown field (allowed: " + allowed + ")");
      }
  }

  std::string text(const json& v, const std::string& entry) const {
    if (!v.is_string()) fail(entry, "must be a string");
    const auto& s = v.get_ref<const std::string&>();
    if (s.find_first_not_of(" \t\r\n") == std::string::npos) fail(entry, "is empty");
    if (s.size() > kMaxTaskInputTextBytes)
      fail(entry, "is longer than " + std::to_string(kMaxTaskInputTextBytes) + " bytes");
    return s;
  }

  fs::path path(const json& v, const std::string& entry) const {
    if (!v.is_string()) fail(entry, "must be a path string");
    const auto& s = v.get_ref<const std::string&>();
    if (s.empty()) fail(entry, "is empty");
    if (s.size() > kMaxPathBytes) fail(entry, "is longer than 4096 bytes");
    if (s.find('\0') != std::string::npos) fail(entry, "holds a NUL character");
    const fs::path p(s);
    return (p.is_absolute() ? p : base_ / p).lexically_normal();
  }

  const json* list(const json& top, const char* key, std::size_t max) const {
    const auto it = top.find(key);
    if (it == top.end()) return nullptr;
    if (!it->is_array()) fail(key, "must be a list");
    if (it->size() > max)
      fail(key, "holds " + std::to_string(it->size()) + " entries; at most " + std::to_string(max));
    return &*it;
  }

  GoalImageInput goal_image(const json& v, const std::string& entry) const {
    GoalImageInput g;
    if (v.is_string()) {
      g.path = path(v, entry);
      return g;
    }
    if (!v.is_object()) fail(entry, "must be an image path or {\"path\", \"caption\"}");
    only_keys(v, entry, {"path", "caption"});
    const auto p = v.find("path");
    if (p == v.end()) fail(entry + ".path", "is missing");
    g.path = path(*p, entry + ".path");
    if (const auto c = v.find("caption"); c != v.end()) g.caption = text(*c, entry + ".caption");
    return g;
  }

  DemonstrationInput demonstration(const json& v, const std::string& entry) const {
    if (!v.is_object()) fail(entry, "must be an object with \"path\" or \"video\"");
    only_keys(v, entry, {"path", "video", "actions", "mode"});
    DemonstrationInput d;
    const auto p = v.find("path"), video = v.find("video"), actions = v.find("actions");
    if ((p == v.end()) == (video == v.end()))
      fail(entry, "needs exactly one of \"path\" (a prepared demonstration) and \"video\"");
    if (p != v.end()) {
      d.path = path(*p, entry + ".path");
      if (actions != v.end())
        fail(entry + ".actions", "belongs to raw videos; a prepared demonstration holds its own");
    } else if (video->is_array()) {
      if (video->empty()) fail(entry + ".video", "is an empty list");
      if (video->size() > 4) fail(entry + ".video", "holds more than 4 views");
      for (std::size_t i = 0; i < video->size(); ++i)
        d.videos.push_back(path((*video)[i], entry + ".video[" + std::to_string(i) + "]"));
    } else {
      d.videos.push_back(path(*video, entry + ".video"));
    }
    if (actions != v.end()) d.actions = path(*actions, entry + ".actions");
    if (const auto m = v.find("mode"); m != v.end()) {
      if (!m->is_string()) fail(entry + ".mode", "must be \"video\" or \"video+action\"");
      const auto& s = m->get_ref<const std::string&>();
      if (s == "video")
        d.mode = DemoMode::video;
      else if (s == "video+action")
        d.mode = DemoMode::video_action;
      else
        fail(entry + ".mode", "\"" + s + "\" is not \"video\" or \"video+action\"");
    }
    return d;
  }

  TaskInput parse(const std::string& bytes) const {
    const json top = json::parse(bytes, nullptr, false);
    if (top.is_discarded()) fail("", "not valid JSON");
    if (!top.is_object()) fail("", "must be a JSON object");
    only_keys(top, "", {"schema_version", "instruction", "text", "goal_images", "demonstrations"});
    if (const auto v = top.find("schema_version"); v != top.end())
      if (!v->is_number_integer() || v->get<long long>() != 1) fail("schema_version", "must be 1");
    TaskInput in;
    in.file = file_;
    if (const auto i = top.find("instruction"); i != top.end())
      in.instruction = text(*i, "instruction");
    if (const auto t = top.find("text"); t != top.end()) {
      if (t->is_string()) {
        in.texts.push_back(text(*t, "text"));
      } else {
        const json* texts = list(top, "text", kMaxTaskInputTexts);
        for (std::size_t i = 0; i < texts->size(); ++i)
          in.texts.push_back(text((*texts)[i], "text[" + std::to_string(i) + "]"));
      }
    }
    if (const json* g = list(top, "goal_images", kMaxTaskInputEntries))
      for (std::size_t i = 0; i < g->size(); ++i)
        in.goal_images.push_back(goal_image((*g)[i], "goal_images[" + std::to_string(i) + "]"));
    if (const json* d = list(top, "demonstrations", kMaxTaskInputEntries))
      for (std::size_t i = 0; i < d->size(); ++i)
        in.demonstrations.push_back(
            demonstration((*d)[i], "demonstrations[" + std::to_string(i) + "]"));
    return in;
  }

 private:
  fs::path file_, base_;
};

void require(const Parser& p, const fs::path& path, const std::string& entry, bool directory_ok) {
  std::error_code ec;
  if (!fs::exists(path, ec)) p.fail(entry, path.string() + " does not exist");
  if (fs::is_directory(path, ec) ? !directory_ok : !fs::is_regular_file(path, ec))
    p.fail(entry, path.string() +
                      (directory_ok ? " is not a file or directory" : " is not a regular file"));
}

}  // namespace

TaskInput parse_task_input(const std::string& text, const fs::path& file) {
  if (text.size() > kMaxTaskInputBytes)
    throw TaskInputError(file, "", "larger than " + std::to_string(kMaxTaskInputBytes) + " bytes");
  return Parser(file).parse(text);
}

TaskInput read_task_input(const fs::path& file) {
  std::error_code ec;
  if (!fs::is_regular_file(file, ec))
    throw TaskInputError(file, "", "not found or not a regular file");
  std::ifstream in(file, std::ios::binary);
  if (!in) throw TaskInputError(file, "", "cannot be read");
  const BoundedRead read = read_bounded(in, kMaxTaskInputBytes);
  if (read.too_large)
    throw TaskInputError(file, "", "larger than " + std::to_string(kMaxTaskInputBytes) + " bytes");
  if (in.bad()) throw TaskInputError(file, "", "cannot be read");
  TaskInput t = parse_task_input(read.bytes, file);
  const Parser p(file);
  for (std::size_t i = 0; i < t.goal_images.size(); ++i)
    require(p, t.goal_images[i].path, "goal_images[" + std::to_string(i) + "].path", false);
  for (std::size_t i = 0; i < t.demonstrations.size(); ++i) {
    const auto& d = t.demonstrations[i];
    const std::string at = "demonstrations[" + std::to_string(i) + "]";
    if (d.prepared()) require(p, d.path, at + ".path", true);
    for (std::size_t v = 0; v < d.videos.size(); ++v)
      require(p, d.videos[v],
              at + ".video" + (d.videos.size() > 1 ? "[" + std::to_string(v) + "]" : ""), false);
    if (d.actions) require(p, *d.actions, at + ".actions", false);
  }
  return t;
}

}  // namespace gptpolicy::context
