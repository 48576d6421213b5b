#include <fstream>
#include <map>
#include <sstream>

#include "gptpolicy/base64.hpp"
#include "gptpolicy/record/run_recorder.hpp"

namespace gptpolicy::record {
namespace {

using nlohmann::json;
namespace fs = std::filesystem;

std::string read_file(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

const char* kPage = R"HTML(<!doctype html>
<html lang="en"><head><meta charset="utf-8"><title>gptpolicy run</title>
<style>
body{font-family:system-ui,sans-serif;margin:0;background:#f4f5f7;color:#1d2330}
header{background:#1d2330;color:#fff;padding:12px 20px}
header h1{font-size:18px;margin:0 0 4px}
.summary span{margin-right:18px}
main{padding:12px 20px}
section.step{background:#fff;border-radius:8px;margin:12px 0;padding:12px;box-shadow:0 1px 2px #0002}
section.step h2{font-size:15px;margin:0 0 8px}
.images img{width:200px;margin-right:6px;border-radius:4px;border:1px solid #ccc}
pre{background:#f0f2f5;padding:6px;white-space:pre-wrap;word-break:break-all;font-size:12px;max-height:220px;overflow:auto}
.rejected{color:#b3261e}.executed{color:#1b6e2a}.answered{color:#2450a6}
table{border-collapse:collapse;font-size:12px}td,th{border:1px solid #ddd;padding:2px 6px}
</style></head><body>
<header><h1 id="title">gptpolicy run</h1><div class="summary" id="summary"></div></header>
<main id="steps"></main>
<script>
const RUN = __RUN__;
function el(tag, cls, text){const e=document.createElement(tag);if(cls)e.className=cls;if(text!==undefined)e.textContent=text;return e;}
function fmt(v){return JSON.stringify(v,null,1);}
const s=RUN.status||{};
document.getElementById('title').textContent='gptpolicy run: '+(RUN.instruction||'');
const sum=document.getElementById('summary');
[['outcome',s.outcome],['source',s.outcome_source],['model outcome',s.model_outcome],['decisions',s.decisions],['elapsed (s)',s.elapsed_s&&s.elapsed_s.toFixed(1)],['simulated (s)',s.sim_time_s&&s.sim_time_s.toFixed(1)],['state',s.state]].forEach(([k,v])=>{sum.appendChild(el('span','',k+': '+(v===undefined||v===null?'-':v)));});
const root=document.getElementById('steps');
RUN.steps.forEach(st=>{
  const sec=el('section','step');sec.dataset.step=st.step;
  const status=st.result?st.result.status:'';
  const h=el('h2','',`step ${st.step}: ${st.request?st.request.name:(st.rejection?'rejected reply':'')}`);
  const badge=el('span',status,' ['+status+(st.result&&st.result.reason?': '+st.result.reason:'')+']');h.appendChild(badge);sec.appendChild(h);
  const imgs=el('div','images');Object.entries(st.images||{}).forEach(([cam,src])=>{const i=el('img');i.src=src;i.alt=cam;i.title=cam;imgs.appendChild(i);});sec.appendChild(imgs);
  sec.appendChild(el('div','', 'reply')); sec.appendChild(el('pre','',st.raw||''));
  if(st.request){sec.appendChild(el('div','','normalized request'));sec.appendChild(el('pre','',fmt(st.request)));}
  if(st.rejection){sec.appendChild(el('div','rejected','rejection'));sec.appendChild(el('pre','',fmt(st.rejection)));}
  const fb=st.result&&st.result.execution_feedback;
  if(fb&&typeof fb==='object'){const t=el('table');const hr=el('tr');['arm','planned TCP','measured TCP','error (m)','settled'].forEach(x=>hr.appendChild(el('th','',x)));t.appendChild(hr);
    Object.entries(fb).forEach(([arm,v])=>{if(!v||!v.target_tcp_pose_xyzquat)return;const r=el('tr');
      [arm,v.target_tcp_pose_xyzquat.slice(0,3).map(x=>x.toFixed(4)).join(', '),v.measured_tcp_pose_xyzquat.slice(0,3).map(x=>x.toFixed(4)).join(', '),(v.translation_error_m||0).toFixed(4),v.settle?String(v.settle.settled):'-'].forEach(x=>r.appendChild(el('td','',x)));t.appendChild(r);});
    sec.appendChild(t);}
  if(st.result){sec.appendChild(el('div','','result'));sec.appendChild(el('pre','',fmt(st.result)));}
  if(st.timing){sec.appendChild(el('div','',`timing: host ${(st.timing.host_s*1000).toFixed(1)} ms, model ${(st.timing.model_s*1000).toFixed(1)} ms, motion ${(st.timing.motion_wall_s).toFixed(2)} s`));}
  root.appendChild(sec);
});
</script></body></html>
)HTML";

}  // namespace

void write_viewer(const fs::path& run) {
  const auto events = read_events(run);
  std::map<int, json> steps;
  std::string instruction;
  for (const auto& e : events) {
    const std::string type = e.value("type", "");
    const int step = e.value("step", 0);
    if (type == "episode_start") instruction = e.value("instruction", "");
    if (type == "decision") {
      json& s = steps[step];
      s["step"] = step;
      s["raw"] = e.value("raw", "");
      if (e.contains("request")) s["request"] = e["request"];
      if (e.contains("rejection")) s["rejection"] = e["rejection"];
    } else if (type == "tool_result" && steps.count(step)) {
      steps[step]["result"] = e["result"];
    } else if (type == "timing" && steps.count(step)) {
      steps[step]["timing"] = e;
    }
  }
  for (auto& [step, s] : steps) {
    json images = json::object();
    const std::string prefix = frame_prefix(step);
    if (fs::exists(run / "frames"))
      for (const auto& f : fs::directory_iterator(run / "frames")) {
        const std::string name = f.path().filename().string();
        if (name.rfind(prefix, 0) != 0) continue;
        const std::string cam = name.substr(prefix.size(), name.size() - prefix.size() - 4);
        images[cam] = "data:image/jpeg;base64," + base64_encode(read_file(f.path()));
      }
    s["images"] = images;
  }
  json run_json = {{"instruction", instruction}, {"steps", json::array()}};
  for (auto& [_, s] : steps) run_json["steps"].push_back(std::move(s));
  std::ifstream st(run / "status.json");
  const json status = json::parse(st, nullptr, false);
  run_json["status"] = status.is_discarded() ? json::object() : status;
  std::string data = run_json.dump(-1, ' ', false, json::error_handler_t::replace);
  // Keep "</script>" inside strings from closing the script element.
  for (size_t pos = data.find("</"); pos != std::string::npos; pos = data.find("</", pos + 3))
    data.replace(pos, 2, "<\\/");
  std::string page = kPage;
  page.replace(page.find("__RUN__"), 7, data);
  std::ofstream(run / "viewer.html") << page;
}

}  // namespace gptpolicy::record
