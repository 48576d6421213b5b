// Keyframe candidates of a demonstration video (paper, "Keyframe Selection"): frames spread
// uniformly over 30 s windows that share their boundary frames (about 2 fps, at most 24 a
// window), plus frames 0.3 s either side of the action log's gripper and stop events, with the
// extra views (wrist cameras) paired to the top view by nearest capture time within 0.1 s.
#pragma once

#include <functional>
#include <map>
#include <string>
#include <vector>

#include "gptpolicy/perception/image.hpp"
#include "gptpolicy/perception/video.hpp"

namespace gptpolicy::context {

struct CandidateOptions {
  double target_fps = 2.0;           //!< uniform spacing aimed at
  int max_per_window = 24;           //!< uniform candidates per window, its boundaries included
  double window_s = 30.0;            //!< longest window; windows share their boundary frames
  double event_margin_s = 0.3;       //!< candidates this far either side of an action event
  double pairing_tolerance_s = 0.1;  //!< an extra view's frame pairs within this of the top's
  int candidate_side = 768;          //!< candidates fit within this (never upscaled)
  int keyframe_side = 1280;          //!< selected keyframes fit within this
};

//! One camera's video as indexed.
struct CandidateVideo {
  std::string camera;
  perception::VideoIndex index;
};

//! A view's frame at a candidate time.
struct CandidateFrame {
  int frame = 0;     //!< index into that view's VideoIndex::frame_times_s
  double t_s = 0.0;  //!< its presentation time
};

struct Candidate {
  double t_s = 0.0;                             //!< the top view's frame time
  std::map<std::string, CandidateFrame> views;  //!< the top view and every paired extra view
  std::vector<std::string> absent;              //!< extra views with no frame within the tolerance
  bool near_event = false;                      //!< added 0.3 s before or after an action event
};

//! Candidates first..last (inclusive); consecutive windows share their boundary candidate.
struct CandidateWindow {
  int first = 0;
  int last = 0;
  double start_s = 0.0, end_s = 0.0;
};

struct KeyframeCandidates {
  std::vector<std::string> cameras;   //!< top first
  std::vector<Candidate> candidates;  //!< strictly increasing t_s
  std::vector<CandidateWindow> windows;
  std::vector<double> event_times_s;  //!< the events used (video time)
  std::vector<std::string> warnings;  //!< unpaired views, events outside the video
  double duration_s = 0.0;            //!< the top view's
};

//! views[0] is the top view. event_times_s are video times (log time minus the log time of the
//! video start). Throws std::invalid_argument for no views, a view without frames or a repeated
//! camera name.
KeyframeCandidates make_keyframe_candidates(const std::vector<CandidateVideo>& views,
                                            const std::vector<double>& event_times_s,
                                            const CandidateOptions& options = {});

//! A candidate's images, camera -> image (absent views missing).
using CandidateImages = std::map<std::string, perception::Image>;

//! Decodes the given candidates' images fitted to max_side, in the order asked.
using CandidateDecoder =
    std::function<std::vector<CandidateImages>(const std::vector<int>& candidates, int max_side)>;

//! A decoder over the videos themselves (perception::decode_video_frames, one call per view).
CandidateDecoder video_candidate_decoder(const std::vector<CandidateVideo>& views,
                                         const KeyframeCandidates& candidates);

}  // namespace gptpolicy::context
