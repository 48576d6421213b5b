#include <algorithm>
#include <fstream>
#include <map>
#include <sstream>
#include <utility>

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
main{padding:12px 20px;display:grid;grid-template-columns:minmax(320px,420px) 1fr;gap:16px;align-items:start}
aside{position:sticky;top:8px;max-height:calc(100vh - 16px);overflow:auto}
aside section{background:#fff;border-radius:8px;margin:12px 0;padding:10px;box-shadow:0 1px 2px #0002}
aside h2{font-size:14px;margin:0 0 6px}
aside video{width:100%;border-radius:4px;background:#000;margin-bottom:4px}
aside .camera{font-size:12px;color:#555;margin-bottom:8px}
aside img{width:100%;border-radius:4px;border:1px solid #ccc}
.ok{color:#1b6e2a}.bad{color:#b3261e}
button.seek{font-size:11px;margin-left:8px}
section.step{background:#fff;border-radius:8px;margin:12px 0;padding:12px;box-shadow:0 1px 2px #0002}
section.step h2{font-size:15px;margin:0 0 8px}
.images img{width:200px;margin-right:6px;border-radius:4px;border:1px solid #ccc}
pre{background:#f0f2f5;padding:6px;white-space:pre-wrap;word-break:break-all;font-size:12px;max-height:220px;overflow:auto}
.rejected{color:#b3261e}.executed{color:#1b6e2a}.answered{color:#2450a6}
table{border-collapse:collapse;font-size:12px}td,th{border:1px solid #ddd;padding:2px 6px}
</style></head><body>
<header><h1 id="title">gptpolicy run</h1><div class="summary" id="summary"></div></header>
<main><aside id="side"><section id="videos"><h2>Videos</h2></section>
<section id="references"><h2>What the model was given</h2></section>
<section id="check"><h2>Task check</h2></section></aside>
<div id="steps"></div></main>
<script>
const RUN = __RUN__;
function el(tag, cls, text){const e=document.createElement(tag);if(cls)e.className=cls;if(text!==undefined)e.textContent=text;return e;}
function fmt(v){return JSON.stringify(v,null,1);}
const s=RUN.status||{};
document.getElementById('title').textContent='gptpolicy run: '+(RUN.instruction||'');
const sum=document.getElementById('summary');
[['outcome',s.outcome],['source',s.outcome_source],['model outcome',s.model_outcome],['decisions',s.decisions],['elapsed (s)',s.elapsed_s&&s.elapsed_s.toFixed(1)],['simulated (s)',s.sim_time_s&&s.sim_time_s.toFixed(1)],['state',s.state]].forEach(([k,v])=>{sum.appendChild(el('span','',k+': '+(v===undefined||v===null?'-':v)));});
const vids=document.getElementById('videos');
if(!(RUN.videos||[]).length)vids.appendChild(el('div','','no video recorded'));
(RUN.videos||[]).forEach(v=>{const d=el('div','camera');const x=el('video');x.src=v.src;x.controls=true;x.muted=true;x.preload='metadata';x.dataset.camera=v.camera;
  x.addEventListener('loadedmetadata',()=>{x.dataset.duration=String(x.duration);});
  x.addEventListener('error',()=>{x.dataset.error=String(x.error?x.error.code:'?');});
  vids.appendChild(x);d.textContent=v.camera;vids.appendChild(d);});
(s.videos||[]).concat(s.video_errors||[]).filter(v=>v&&v.error).forEach(v=>{vids.appendChild(el('div','bad','video '+(v.camera||'')+': '+v.error));});
const refs=document.getElementById('references');
if(!(RUN.references||[]).length)refs.appendChild(el('div','','the instruction only (no reference input)'));
(RUN.references||[]).forEach(r=>{if(r.src){const i=el('img');i.src=r.src;i.alt=r.label||'';i.title=(r.source||'')+' '+(r.camera||'');refs.appendChild(i);refs.appendChild(el('div','camera',(r.label||'')+(r.camera?' ('+r.camera+')':'')));}else if(r.text!==undefined){refs.appendChild(el('div','',r.text));}});
if(RUN.instruction)refs.appendChild(el('pre','','instruction: '+RUN.instruction));
const chk=document.getElementById('check');
const checks=[['simulator',s.task_check],['simulator',s.simulator_check]].filter(([,v])=>v!==undefined&&v!==null);
chk.appendChild(el('div',s.outcome==='success'?'ok':(s.outcome==='failure'?'bad':''),'outcome: '+(s.outcome||'-')+' ('+(s.outcome_source||'-')+')'));
if(!checks.length)chk.appendChild(el('div','','no simulator check recorded'));
checks.forEach(([k,v])=>{chk.appendChild(el('pre','',fmt(v)));});
function seek(t){document.querySelectorAll('aside video').forEach(x=>{try{x.currentTime=Math.max(0,Math.min(t,x.duration||t));}catch(e){}});}
const root=document.getElementById('steps');
RUN.steps.forEach(st=>{
  const sec=el('section','step');sec.dataset.step=st.step;
  const status=st.result?st.result.status:'';
  const h=el('h2','',`step ${st.step}: ${st.request?st.request.name:(st.rejection?'rejected reply':'')}`);
  const badge=el('span',status,' ['+status+(st.result&&st.result.reason?': '+st.result.reason:'')+']');h.appendChild(badge);
  if(typeof st.sim_time_s==='number'){const b=el('button','seek','video at '+st.sim_time_s.toFixed(1)+' s');b.onclick=()=>seek(st.sim_time_s);h.appendChild(b);}
  sec.appendChild(h);
  (st.messages||[]).forEach(m=>sec.appendChild(el('div','message',`operator message (${m.source}): ${m.text}`)));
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
  if(st.timing){sec.appendChild(el('div','',`timing: host ${(st.timing.host_s*1000).toFixed(1)} ms, model ${(st.timing.model_s*1000).toFixed(1)} ms, motion ${(st.timing.motion_wall_s).toFixed(2)} s`+(typeof st.think_s==='number'?`, think time ${st.think_s.toFixed(2)} s simulated`:'')));}
  root.appendChild(sec);
});
</script></body></html>
)HTML";

// Relative links: the page plays the files beside it, from disk or from any server of the run.
json videos(const fs::path& run) {
  json out = json::array();
  std::vector<std::string> cameras;
  std::error_code ec;
  for (const auto& f : fs::directory_iterator(run / "video", ec))
    if (f.is_regular_file() && f.path().extension() == ".mp4")
      cameras.push_back(f.path().stem().string());
  std::sort(cameras.begin(), cameras.end(), [](const std::string& a, const std::string& b) {
    return std::make_pair(a != "top", a) < std::make_pair(b != "top", b);  // the overview first
  });
  for (const auto& c : cameras) out.push_back({{"camera", c}, {"src", "video/" + c + ".mp4"}});
  return out;
}

// references.json (RunRecorder::reference_*): texts and images inline, in the order given.
json references(const fs::path& run) {
  json out = json::array();
  std::ifstream in(run / "references.json");
  const json list = json::parse(in, nullptr, false);
  if (!list.is_array()) return out;
  for (const auto& r : list) {
    if (!r.is_object()) continue;
    json item = json::object();
    for (const char* k : {"text", "label", "source", "camera"})
      if (r.contains(k) && r[k].is_string()) item[k] = r[k];
    if (r.contains("file") && r["file"].is_string()) {
      const fs::path file = fs::path(r["file"].get<std::string>()).filename();  // no escape
      const std::string bytes = read_file(run / "references" / file);
      if (!bytes.empty()) item["src"] = "data:image/jpeg;base64," + base64_encode(bytes);
    }
    out.push_back(std::move(item));
  }
  return out;
}

}  // namespace

void write_viewer(const fs::path& run) {
  const auto events = read_events(run);
  std::map<int, json> steps;
  std::string instruction;
  // Events are read back from disk: a field of the wrong type is treated as absent.
  auto text = [](const json& e, const char* key) {
    const auto it = e.find(key);
    return it != e.end() && it->is_string() ? it->get<std::string>() : std::string();
  };
  for (const auto& e : events) {
    const std::string type = text(e, "type");
    const auto step_it = e.find("step");
    if (step_it == e.end() || !step_it->is_number_integer() ||
        step_it->get<long long>() < 0 || step_it->get<long long>() > 10'000'000)
      continue;
    const int step = static_cast<int>(step_it->get<long long>());
    if (type == "episode_start") instruction = text(e, "instruction");
    if (type == "decision") {
      json& s = steps[step];
      s["step"] = step;
      s["raw"] = text(e, "raw");
      if (e.contains("request")) s["request"] = e["request"];
      if (e.contains("rejection")) s["rejection"] = e["rejection"];
    } else if (type == "tool_result" && steps.count(step)) {
      if (e.contains("result")) steps[step]["result"] = e["result"];
      if (e.contains("sim_time_s") && e["sim_time_s"].is_number())
        steps[step]["sim_time_s"] = e["sim_time_s"];
    } else if (type == "timing" && steps.count(step)) {
      steps[step]["timing"] = e;
    } else if (type == "think_time" && e.contains("seconds") && e["seconds"].is_number()) {
      steps[step]["think_s"] = e["seconds"];
    } else if (type == "operator_message") {
      steps[step]["step"] = step;
      steps[step]["messages"].push_back({{"source", text(e, "source")}, {"text", text(e, "text")}});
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
  json run_json = {{"instruction", instruction},
                   {"steps", json::array()},
                   {"videos", videos(run)},
                   {"references", references(run)}};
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
