#include "gptpolicy/context/keyframe_candidates.hpp"

#include <algorithm>
#include <cmath>
#include <set>
#include <sstream>
#include <stdexcept>

namespace gptpolicy::context {
namespace {

struct TopPick {
  int frame = 0;
  bool near_event = false;
};

std::string format_s(double t) {
  std::ostringstream s;
  s.precision(3);
  s << std::fixed << t;
  return s.str();
}

}  // namespace

KeyframeCandidates make_keyframe_candidates(const std::vector<CandidateVideo>& views,
                                            const std::vector<double>& event_times_s,
                                            const CandidateOptions& options) {
  if (views.empty()) throw std::invalid_argument("keyframe candidates need at least one video");
  std::set<std::string> names;
  for (const auto& v : views) {
    if (v.index.frame_times_s.empty())
      throw std::invalid_argument(v.index.file.string() + ": no decoded frame");
    if (!names.insert(v.camera).second)
      throw std::invalid_argument("camera " + v.camera + " given twice");
  }
  if (!(options.target_fps > 0.0) || options.max_per_window < 2 || !(options.window_s > 0.0))
    throw std::invalid_argument("keyframe candidates: fps, window and cap must be positive");

  KeyframeCandidates out;
  for (const auto& v : views) out.cameras.push_back(v.camera);
  const auto& top = views.front().index;
  const auto& times = top.frame_times_s;
  const double duration = times.back() - times.front();
  out.duration_s = duration;

  // Windows of equal length, none longer than window_s; each boundary is a candidate of both.
  const int windows = std::max(1, static_cast<int>(std::ceil(duration / options.window_s - 1e-9)));
  const double length = duration / windows;
  std::map<int, TopPick> picks;  // top frame -> pick (ordered by frame, so by time)
  std::vector<int> boundary_frames;
  for (int w = 0; w <= windows; ++w) {
    const double t = w == windows ? duration : w * length;
    boundary_frames.push_back(perception::nearest_frame(top, times.front() + t));
  }
  for (int w = 0; w < windows; ++w) {
    const double start = w * length;
    const int n = std::clamp(static_cast<int>(std::floor(length * options.target_fps + 1e-9)) + 1,
                             2, options.max_per_window);
    for (int i = 0; i < n; ++i) {
      const double t = start + length * i / (n - 1);
      picks.emplace(perception::nearest_frame(top, times.front() + t), TopPick{});
    }
    picks.emplace(boundary_frames[w], TopPick{});
    picks.emplace(boundary_frames[w + 1], TopPick{});
  }

  // Frames either side of every event inside the video.
  for (double e : event_times_s) {
    if (!std::isfinite(e) || e < -options.event_margin_s || e > duration + options.event_margin_s) {
      out.warnings.push_back("action event at t=" + format_s(e) +
                             " s lies outside the video; no candidate added for it");
      continue;
    }
    out.event_times_s.push_back(e);
    for (double t : {e - options.event_margin_s, e + options.event_margin_s}) {
      const double clamped = std::clamp(t, 0.0, duration);
      picks[perception::nearest_frame(top, times.front() + clamped)].near_event = true;
    }
  }

  std::map<int, int> candidate_of_frame;
  std::map<std::string, int> unpaired;
  for (const auto& [frame, pick] : picks) {
    Candidate c;
    c.t_s = times[frame];
    c.near_event = pick.near_event;
    c.views[views.front().camera] = {frame, times[frame]};
    for (std::size_t v = 1; v < views.size(); ++v) {
      const auto& idx = views[v].index;
      const int f = perception::nearest_frame(idx, c.t_s);
      if (f >= 0 && std::abs(idx.frame_times_s[f] - c.t_s) <= options.pairing_tolerance_s + 1e-9) {
        c.views[views[v].camera] = {f, idx.frame_times_s[f]};
      } else {
        c.absent.push_back(views[v].camera);
        ++unpaired[views[v].camera];
      }
    }
    candidate_of_frame[frame] = static_cast<int>(out.candidates.size());
    out.candidates.push_back(std::move(c));
  }
  for (const auto& [camera, n] : unpaired)
    out.warnings.push_back(camera + " has no frame within " +
                           format_s(options.pairing_tolerance_s) + " s of the top view at " +
                           std::to_string(n) + " of " + std::to_string(out.candidates.size()) +
                           " candidate times; that view is absent there");
  for (int w = 0; w < windows; ++w)
    out.windows.push_back({candidate_of_frame.at(boundary_frames[w]),
                           candidate_of_frame.at(boundary_frames[w + 1]),
                           out.candidates[candidate_of_frame.at(boundary_frames[w])].t_s,
                           out.candidates[candidate_of_frame.at(boundary_frames[w + 1])].t_s});
  return out;
}

CandidateDecoder video_candidate_decoder(const std::vector<CandidateVideo>& views,
                                         const KeyframeCandidates& candidates) {
  return [&views, &candidates](const std::vector<int>& wanted, int max_side) {
    std::vector<CandidateImages> out(wanted.size());
    for (const auto& view : views) {
      std::vector<int> frames;
      for (int c : wanted) {
        const auto& cand = candidates.candidates.at(static_cast<std::size_t>(c));
        if (const auto it = cand.views.find(view.camera); it != cand.views.end())
          frames.push_back(it->second.frame);
      }
      if (frames.empty()) continue;
      std::map<int, perception::Image> by_frame;
      for (auto& f : perception::decode_video_frames(view.index, frames, max_side))
        by_frame[f.index] = std::move(f.image);
      for (std::size_t i = 0; i < wanted.size(); ++i) {
        const auto& cand = candidates.candidates.at(static_cast<std::size_t>(wanted[i]));
        if (const auto it = cand.views.find(view.camera); it != cand.views.end())
          if (const auto img = by_frame.find(it->second.frame); img != by_frame.end())
            out[i][view.camera] = img->second;
      }
    }
    return out;
  };
}

}  // namespace gptpolicy::context
