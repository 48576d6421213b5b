#include "gptpolicy/context/keyframe_selection.hpp"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <numeric>
#include <map>
#include <set>
#include <sstream>
#include <stdexcept>

#include "gptpolicy/data_paths.hpp"
#include "gptpolicy/protocol/reply.hpp"

namespace gptpolicy::context {
namespace {

using nlohmann::json;

std::string format_s(double t, int decimals = 3) {
  std::ostringstream s;
  s.precision(decimals);
  s << std::fixed << t;
  return s.str();
}

Unexpected<SelectionRejection> refuse(SelectionRejectionReason r, std::string message) {
  return unexpected(SelectionRejection{r, std::move(message)});
}

int effective_limit(const SelectionSettings& settings, int views) {
  const int cap = keyframe_limit(views);
  return settings.max_keyframes > 0 ? std::min(settings.max_keyframes, cap) : cap;
}

// A string annotation: absent and null read as empty, anything but a string is refused.
bool read_text(const json& item, const char* key, std::string& out) {
  const auto it = item.find(key);
  if (it == item.end() || it->is_null()) return true;
  if (!it->is_string()) return false;
  out = it->get<std::string>();
  return true;
}

// An integral JSON number as an int, or nothing.
std::optional<long long> read_index(const json& v) {
  if (v.is_number_unsigned()) {
    const auto u = v.get<unsigned long long>();
    if (u > 1'000'000'000ULL) return 1'000'000'000LL;  // out of every range; refused by caller
    return static_cast<long long>(u);
  }
  if (v.is_number_integer()) return v.get<long long>();
  if (v.is_number_float()) {
    const double d = v.get<double>();
    if (std::isfinite(d) && std::floor(d) == d && std::abs(d) < 1e9)
      return static_cast<long long>(d);
  }
  return std::nullopt;
}

std::string read_prompt(const std::string& path, const char* name) {
  const std::filesystem::path p =
      path.empty() ? asset_dir() / "prompts" / name : std::filesystem::path(path);
  std::ifstream in(p, std::ios::binary);
  if (!in) throw std::runtime_error("cannot open the prompt " + p.string());
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

std::string stage_note_before(const std::vector<StageNote>& stages, double t, std::string* tool) {
  const StageNote* best = nullptr;
  for (const auto& s : stages)
    if (s.t_s <= t + 1e-6 && (!best || s.t_s >= best->t_s)) best = &s;
  if (!best) return "";
  if (tool) *tool = best->tool;
  return best->note.empty() ? best->tool : best->note;
}

void add_images(Turn& turn, const Candidate& cand, int index, const CandidateImages& images,
                const std::vector<std::string>& cameras) {
  for (const auto& camera : cameras) {
    const auto it = images.find(camera);
    if (it == images.end() || it->second.empty()) continue;
    turn.blocks.push_back(Block::make_image(perception::encode_jpeg(it->second, 85),
                                            "candidate_" + std::to_string(index) + "_" + camera,
                                            "demonstration", camera, false, it->second.width,
                                            it->second.height));
  }
  (void)cand;
}

std::string candidate_line(const KeyframeCandidates& cands, int index,
                           const std::vector<StageNote>& stages) {
  const auto& c = cands.candidates[static_cast<std::size_t>(index)];
  std::string line = "Candidate " + std::to_string(index) + ": t=" + format_s(c.t_s) + "s";
  std::string views;
  for (const auto& camera : cands.cameras)
    if (c.views.count(camera)) views += (views.empty() ? "" : ", ") + camera;
  line += ", views: " + views;
  if (!c.absent.empty()) {
    std::string absent;
    for (const auto& a : c.absent) absent += (absent.empty() ? "" : ", ") + a;
    line += " (not captured within 0.1 s: " + absent + ")";
  }
  if (const auto note = stage_note_before(stages, c.t_s, nullptr); !note.empty())
    line += ", recorded stage: " + note;
  if (c.near_event) line += ", next to a recorded gripper or stop event";
  return line;
}

std::string annotation_text(const SelectedKeyframe& k) {
  json a = {{"stage", k.stage}, {"subtask", k.subtask}, {"observation", k.observation},
            {"roles", k.roles}, {"result", k.result},   {"reason", k.reason}};
  return a.dump();
}

// One request and its retries: the first reply that passes the rules, or why none did.
Expected<KeyframeSelection, std::string> ask(const ModelCall& model, Conversation conversation,
                                             const ReplyRules& rules, int retries,
                                             const std::string& stage, std::ostream* progress,
                                             ModelSelectionStats& stats) {
  std::string last;
  for (int attempt = 0; attempt <= retries; ++attempt) {
    ++stats.calls;
    auto reply = model(conversation);
    if (!reply) return unexpected("the model call failed: " + reply.error());
    auto parsed = parse_selection_reply(*reply, rules);
    if (parsed) return std::move(parsed).value();
    ++stats.refused;
    last = std::string(to_string(parsed.error().reason)) + ": " + parsed.error().message;
    if (progress) *progress << "keyframes: " << stage << ": reply refused (" << last << ")\n";
    Turn assistant;
    assistant.role = Turn::Role::assistant;
    assistant.blocks.push_back(Block::make_text(*reply));
    conversation.turns.push_back(std::move(assistant));
    Turn user;
    user.blocks.push_back(Block::make_text(
        "Your reply was refused (" + last +
        "). Reply again with only the JSON object matching the output schema, using only the "
        "candidate indices supplied, in increasing order."));
    conversation.turns.push_back(std::move(user));
  }
  return unexpected("no valid reply after " + std::to_string(retries + 1) +
                    " attempts; the last was refused (" + last + ")");
}

std::string system_text(const std::string& prompt, const ReplyRules& rules) {
  return prompt + "\n\n## Output schema\n\n" + selection_output_schema(rules).dump(2) + "\n";
}

}  // namespace

int keyframe_limit(int views) { return std::min(24, 48 / std::max(1, views)); }

json SelectionSettings::to_json() const {
  return {{"max_keyframes", max_keyframes},
          {"heuristic_target", heuristic_target},
          {"scene_change_min", scene_change_min},
          {"retries", retries},
          {"image_side", image_side},
          {"max_review_images", max_review_images}};
}

json to_json(const KeyframeSelection& selection) {
  json kfs = json::array();
  for (const auto& k : selection.keyframes)
    kfs.push_back({{"index", k.candidate},
                   {"stage", k.stage},
                   {"subtask", k.subtask},
                   {"observation", k.observation},
                   {"roles", k.roles},
                   {"result", k.result},
                   {"reason", k.reason}});
  return {{"selector", selection.selector}, {"summary", selection.summary}, {"keyframes", kfs}};
}

const char* to_string(SelectionRejectionReason r) {
  switch (r) {
    case SelectionRejectionReason::malformed_json:
      return "malformed_json";
    case SelectionRejectionReason::wrong_type:
      return "wrong_type";
    case SelectionRejectionReason::missing_field:
      return "missing_field";
    case SelectionRejectionReason::unknown_index:
      return "unknown_index";
    case SelectionRejectionReason::not_chronological:
      return "not_chronological";
    case SelectionRejectionReason::too_many:
      return "too_many";
    case SelectionRejectionReason::empty:
      return "empty";
    case SelectionRejectionReason::missing_required:
      return "missing_required";
  }
  return "unknown";
}

Expected<KeyframeSelection, SelectionRejection> parse_selection_reply(std::string_view text,
                                                                      const ReplyRules& rules) {
  using R = SelectionRejectionReason;
  auto object = protocol::extract_object(text);
  if (!object) return refuse(R::malformed_json, object.error().message);
  const json& j = *object;
  KeyframeSelection out;
  out.selector = "model";
  if (!read_text(j, "summary", out.summary))
    return refuse(R::wrong_type, "summary must be a string");
  const auto kfs = j.find("keyframes");
  if (kfs == j.end() || kfs->is_null()) return refuse(R::missing_field, "keyframes is missing");
  if (!kfs->is_array()) return refuse(R::wrong_type, "keyframes must be an array");
  if (kfs->empty()) return refuse(R::empty, "keyframes is empty");
  if (static_cast<long long>(kfs->size()) > rules.max_keyframes)
    return refuse(R::too_many, std::to_string(kfs->size()) + " keyframes, at most " +
                                   std::to_string(rules.max_keyframes) + " allowed");
  long long previous = -1;
  for (std::size_t i = 0; i < kfs->size(); ++i) {
    const json& item = (*kfs)[i];
    const std::string at = "keyframes[" + std::to_string(i) + "]";
    if (!item.is_object()) return refuse(R::wrong_type, at + " must be an object");
    const auto idx = item.find("index");
    if (idx == item.end() || idx->is_null())
      return refuse(R::missing_field, at + ".index is missing");
    const auto index = read_index(*idx);
    if (!index) return refuse(R::wrong_type, at + ".index must be an integer");
    if (!std::binary_search(rules.allowed.begin(), rules.allowed.end(), *index))
      return refuse(R::unknown_index,
                    at + ".index " + std::to_string(*index) + " is not a supplied candidate");
    if (*index <= previous)
      return refuse(R::not_chronological, at + ".index " + std::to_string(*index) +
                                              " does not follow " + std::to_string(previous));
    previous = *index;
    SelectedKeyframe k;
    k.candidate = static_cast<int>(*index);
    for (auto [key, field] : {std::pair{"stage", &k.stage},
                              {"subtask", &k.subtask},
                              {"observation", &k.observation},
                              {"result", &k.result},
                              {"reason", &k.reason}})
      if (!read_text(item, key, *field))
        return refuse(R::wrong_type, at + "." + key + " must be a string");
    if (const auto roles = item.find("roles"); roles != item.end() && !roles->is_null()) {
      if (!roles->is_object()) return refuse(R::wrong_type, at + ".roles must be an object");
      for (const char* arm : {"left", "right"}) {
        std::string role;
        if (!read_text(*roles, arm, role))
          return refuse(R::wrong_type, at + ".roles." + arm + " must be a string");
        if (!role.empty()) k.roles[arm] = role;
      }
    }
    out.keyframes.push_back(std::move(k));
  }
  for (int r : rules.required)
    if (std::none_of(out.keyframes.begin(), out.keyframes.end(),
                     [r](const SelectedKeyframe& k) { return k.candidate == r; }))
      return refuse(
          R::missing_required,
          "frame " + std::to_string(r) + " (the first or last of the demonstration) must be kept");
  return out;
}

json selection_output_schema(const ReplyRules& rules) {
  const json text = {{"type", "string"}};
  json item = {
      {"type", "object"},
      {"additionalProperties", false},
      {"required", {"index", "stage", "subtask", "observation", "roles", "result", "reason"}},
      {"properties",
       {{"index", {{"type", "integer"}, {"enum", rules.allowed}}},
        {"stage", text},
        {"subtask", text},
        {"observation", text},
        {"roles",
         {{"type", "object"},
          {"additionalProperties", false},
          {"required", {"left", "right"}},
          {"properties", {{"left", text}, {"right", text}}}}},
        {"result", text},
        {"reason", text}}}};
  return {{"type", "object"},
          {"additionalProperties", false},
          {"required", {"summary", "keyframes"}},
          {"properties",
           {{"summary", text},
            {"keyframes",
             {{"type", "array"},
              {"minItems", 1},
              {"maxItems", rules.max_keyframes},
              {"items", item}}}}}};
}

KeyframeSelection select_keyframes_heuristic(const KeyframeCandidates& cands,
                                             const CandidateDecoder& decode,
                                             const std::vector<StageNote>& stages,
                                             const SelectionSettings& settings) {
  const int n = static_cast<int>(cands.candidates.size());
  if (n == 0) throw std::invalid_argument("no keyframe candidates");
  const int limit = effective_limit(settings, static_cast<int>(cands.cameras.size()));
  // Short videos get about every other candidate at most: neighbours 0.5 s apart repeat.
  const int target = std::clamp(std::min(settings.heuristic_target, (n + 1) / 2 + 1), 2, limit);

  // Difference of each candidate from the one before, over the views both have (small images).
  std::vector<double> change(static_cast<std::size_t>(n), 0.0);
  CandidateImages previous;
  constexpr int kChunk = 48;
  constexpr int kThumbSide = 96;
  for (int start = 0; start < n; start += kChunk) {
    std::vector<int> ids(static_cast<std::size_t>(std::min(kChunk, n - start)));
    std::iota(ids.begin(), ids.end(), start);
    auto images = decode(ids, kThumbSide);
    for (std::size_t k = 0; k < ids.size() && k < images.size(); ++k) {
      CandidateImages thumbs;
      for (auto& [camera, image] : images[k]) thumbs[camera] = perception::resize_to_fit(image, 48);
      if (ids[k] > 0) {
        double sum = 0.0;
        int views = 0;
        for (const auto& [camera, image] : thumbs) {
          const auto it = previous.find(camera);
          if (it == previous.end() || it->second.width != image.width ||
              it->second.height != image.height || image.empty())
            continue;
          sum += perception::mean_abs_difference(it->second, image);
          ++views;
        }
        change[static_cast<std::size_t>(ids[k])] = views ? sum / views : 0.0;
      }
      previous = std::move(thumbs);
    }
  }

  std::vector<std::pair<int, std::string>> picks;  // in priority order
  std::set<int> chosen;
  auto add = [&](int c, std::string reason, int cap) {
    if (c < 0 || c >= n || static_cast<int>(chosen.size()) >= cap || chosen.count(c)) return;
    chosen.insert(c);
    picks.emplace_back(c, std::move(reason));
  };
  add(0, "first frame of the demonstration", limit);
  add(n - 1, "last frame of the demonstration", limit);
  // Event frames grouped by their event; when the events outnumber the budget, events spread
  // evenly over the whole demonstration are kept (both sides each), not the earliest ones.
  std::map<double, std::vector<int>> by_event;
  for (int c = 0; c < n && !cands.event_times_s.empty(); ++c) {
    if (!cands.candidates[static_cast<std::size_t>(c)].near_event) continue;
    const double t = cands.candidates[static_cast<std::size_t>(c)].t_s;
    double nearest = cands.event_times_s.front();
    for (double e : cands.event_times_s)
      if (std::abs(e - t) < std::abs(nearest - t)) nearest = e;
    by_event[nearest].push_back(c);
  }
  std::vector<std::pair<double, std::vector<int>>> events(by_event.begin(), by_event.end());
  const int room = std::max(0, limit - static_cast<int>(chosen.size()));
  const int groups = static_cast<int>(events.size());
  const int keep = std::min(groups, std::max(1, room / 2));
  for (int i = 0; i < keep; ++i) {
    const int g = keep == 1 ? groups / 2 : static_cast<int>(std::lround(1.0 * i * (groups - 1) / (keep - 1)));
    const auto& [nearest, members] = events[static_cast<std::size_t>(g)];
    for (int c : members) {
      const double t = cands.candidates[static_cast<std::size_t>(c)].t_s;
      add(c,
          std::string(t < nearest ? "before" : "after") +
              " a recorded gripper or stop event at t=" + format_s(nearest) + "s",
          limit);
    }
  }
  std::vector<double> sorted(change.begin() + 1, change.end());
  std::sort(sorted.begin(), sorted.end());
  const double median = sorted.empty() ? 0.0 : sorted[sorted.size() / 2];
  const double threshold = std::max(settings.scene_change_min, 2.0 * median);
  std::vector<int> by_change(static_cast<std::size_t>(std::max(0, n - 1)));
  std::iota(by_change.begin(), by_change.end(), 1);
  std::stable_sort(by_change.begin(), by_change.end(),
                   [&](int a, int b) { return change[a] > change[b]; });
  for (int c : by_change) {
    if (change[static_cast<std::size_t>(c)] < threshold) break;
    const std::string size = format_s(change[static_cast<std::size_t>(c)], 1);
    add(c - 1, "before a scene change (mean difference " + size + ")", limit);
    add(c, "after a scene change (mean difference " + size + ")", limit);
  }
  // Fill at equal steps of cumulative motion energy, so that long motions get more frames.
  std::vector<double> cumulative(static_cast<std::size_t>(n), 0.0);
  for (int c = 1; c < n; ++c) cumulative[c] = cumulative[c - 1] + change[c];
  const double total = cumulative.back();
  if (total >= settings.scene_change_min)
    for (int k = 1; k < target - 1; ++k) {
      const double goal = total * k / (target - 1);
      const int c = static_cast<int>(std::lower_bound(cumulative.begin(), cumulative.end(), goal) -
                                     cumulative.begin());
      add(c,
          "motion energy: " + format_s(100.0 * cumulative[std::min(c, n - 1)] / total, 0) +
              "% of the demonstration's motion by here",
          target);
    }

  std::sort(picks.begin(), picks.end());
  KeyframeSelection out;
  out.selector = "heuristic";
  out.summary =
      "Keyframes chosen offline by scene change, motion energy and recorded events; the "
      "annotations are not verified by a model.";
  for (auto& [c, reason] : picks) {
    SelectedKeyframe k;
    k.candidate = c;
    k.reason = std::move(reason);
    k.stage =
        stage_note_before(stages, cands.candidates[static_cast<std::size_t>(c)].t_s, &k.subtask);
    out.keyframes.push_back(std::move(k));
  }
  return out;
}

Expected<KeyframeSelection, ModelSelectionError> select_keyframes_by_model(
    const KeyframeCandidates& cands, const CandidateDecoder& decode, const ModelCall& model,
    const std::string& instruction, const std::vector<StageNote>& stages,
    const SelectionSettings& settings, std::ostream* progress, ModelSelectionStats* stats_out) {
  ModelSelectionStats stats;
  const int n = static_cast<int>(cands.candidates.size());
  if (n == 0 || !model)
    return unexpected(ModelSelectionError{"setup", "no candidates or no model"});
  const int limit = effective_limit(settings, static_cast<int>(cands.cameras.size()));
  std::string p0a, p0b;
  try {
    p0a = read_prompt(settings.p0a_path, "p0a.md");
    p0b = read_prompt(settings.p0b_path, "p0b.md");
  } catch (const std::exception& e) {
    return unexpected(ModelSelectionError{"setup", e.what()});
  }
  std::string cameras;
  for (const auto& c : cands.cameras) cameras += (cameras.empty() ? "" : ", ") + c;
  const std::string task = "Task: " + (instruction.empty() ? "(not given)" : instruction);

  std::map<int, SelectedKeyframe> preliminary;
  const int windows = static_cast<int>(cands.windows.size());
  for (int w = 0; w < windows; ++w) {
    const auto& win = cands.windows[static_cast<std::size_t>(w)];
    const std::string stage = "window " + std::to_string(w + 1) + "/" + std::to_string(windows);
    ReplyRules rules;
    for (int c = win.first; c <= win.last; ++c) rules.allowed.push_back(c);
    rules.max_keyframes = std::min(limit, static_cast<int>(rules.allowed.size()));
    Conversation conv;
    conv.system = system_text(p0a, rules);
    conv.tools = json::array();
    Turn turn;
    turn.blocks.push_back(Block::make_text(
        task + "\nVideo window " + std::to_string(w + 1) + " of " + std::to_string(windows) +
        ": t=" + format_s(win.start_s) + "s to " + format_s(win.end_s) + "s of a " +
        format_s(cands.duration_s) + " s demonstration; views: " + cameras + ". " +
        std::to_string(rules.allowed.size()) + " candidates follow in chronological order; " +
        "select at most " + std::to_string(rules.max_keyframes) + "."));
    std::vector<CandidateImages> images;
    try {
      images = decode(rules.allowed, settings.image_side);
    } catch (const std::exception& e) {
      return unexpected(ModelSelectionError{stage, e.what()});
    }
    for (std::size_t k = 0; k < rules.allowed.size(); ++k) {
      const int c = rules.allowed[k];
      turn.blocks.push_back(Block::make_text(candidate_line(cands, c, stages)));
      if (k < images.size())
        add_images(turn, cands.candidates[static_cast<std::size_t>(c)], c, images[k],
                   cands.cameras);
    }
    conv.turns.push_back(std::move(turn));
    auto got = ask(model, std::move(conv), rules, settings.retries, stage, progress, stats);
    if (!got) {
      if (stats_out) *stats_out = stats;
      return unexpected(ModelSelectionError{stage, got.error()});
    }
    for (auto& k : got->keyframes) preliminary.emplace(k.candidate, std::move(k));
    if (progress)
      *progress << "keyframes: " << stage << " (t=" << format_s(win.start_s, 1) << "-"
                << format_s(win.end_s, 1) << " s, " << rules.allowed.size()
                << " candidates): " << got->keyframes.size() << " selected\n";
  }
  // The review always sees the demonstration's first and last frames.
  for (int c : {0, n - 1})
    if (!preliminary.count(c)) {
      SelectedKeyframe k;
      k.candidate = c;
      k.reason = c == 0 ? "first frame of the demonstration (added by the host)"
                        : "last frame of the demonstration (added by the host)";
      preliminary.emplace(c, std::move(k));
    }
  std::vector<int> review;
  for (const auto& [c, k] : preliminary) review.push_back(c);
  const int views = std::max<int>(1, static_cast<int>(cands.cameras.size()));
  const int max_frames = std::max(2, settings.max_review_images / views);
  if (static_cast<int>(review.size()) > max_frames) {
    // Thin evenly, keeping the ends, so the request stays within the APIs' image limits.
    std::vector<int> thinned;
    for (int i = 0; i < max_frames; ++i)
      thinned.push_back(review[static_cast<std::size_t>(
          std::llround(static_cast<double>(i) * (review.size() - 1) / (max_frames - 1)))]);
    thinned.erase(std::unique(thinned.begin(), thinned.end()), thinned.end());
    if (progress)
      *progress << "keyframes: review: " << review.size() << " preliminary frames thinned to "
                << thinned.size() << " to stay within " << settings.max_review_images
                << " images\n";
    review = std::move(thinned);
  }
  ReplyRules rules;
  rules.allowed = review;
  rules.max_keyframes = limit;
  rules.required = {0, n - 1};
  Conversation conv;
  conv.system = system_text(p0b, rules);
  conv.tools = json::array();
  Turn turn;
  turn.blocks.push_back(Block::make_text(
      task + "\nPreliminary keyframes of a " + format_s(cands.duration_s) +
      " s demonstration, selected per window and not yet deduplicated: " +
      std::to_string(review.size()) + " frames; views: " + cameras + ". Keep frame 0 and frame " +
      std::to_string(n - 1) + " (the first and last) and at most " + std::to_string(limit) +
      " frames in all."));
  std::vector<CandidateImages> images;
  try {
    images = decode(review, settings.image_side);
  } catch (const std::exception& e) {
    return unexpected(ModelSelectionError{"review", e.what()});
  }
  for (std::size_t k = 0; k < review.size(); ++k) {
    const int c = review[k];
    std::string line = candidate_line(cands, c, stages);
    line.replace(0, std::string("Candidate").size(), "Frame");
    turn.blocks.push_back(
        Block::make_text(line + "; window annotation: " + annotation_text(preliminary.at(c))));
    if (k < images.size())
      add_images(turn, cands.candidates[static_cast<std::size_t>(c)], c, images[k], cands.cameras);
  }
  conv.turns.push_back(std::move(turn));
  auto got = ask(model, std::move(conv), rules, settings.retries, "review", progress, stats);
  if (stats_out) *stats_out = stats;
  if (!got) return unexpected(ModelSelectionError{"review", got.error()});
  if (progress)
    *progress << "keyframes: review of " << review.size() << " frames: " << got->keyframes.size()
              << " kept\n";
  got->selector = "model";
  return std::move(got).value();
}

}  // namespace gptpolicy::context
