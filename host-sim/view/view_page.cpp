#include "view/view_page.hpp"

#include <cmath>
#include <cstdio>

#include "io/json.hpp"
#include "io/svg_plot.hpp"

namespace bracelet::hostsim::view {

namespace {

// Appends round(v * scale) or null (non-finite v), comma-separated after the first.
void append_scaled(std::string& s, double v, double scale, bool& first) {
  if (!first) s += ',';
  first = false;
  if (!std::isfinite(v)) {
    s += "null";
    return;
  }
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.0f", std::round(v * scale));
  s += std::string(buf) == "-0" ? "0" : buf;
}

template <typename Vec>
void append_points(std::string& s, const char* key, const std::vector<Vec>& a,
                   const std::vector<Vec>* b, double scale) {
  s += ",\"";
  s += key;
  s += "\":[";
  bool first = true;
  for (std::size_t k = 0; k < a.size(); ++k) {
    for (int c = 0; c < a[k].size(); ++c) append_scaled(s, a[k](c), scale, first);
    if (b != nullptr)
      for (int c = 0; c < (*b)[k].size(); ++c) append_scaled(s, (*b)[k](c), scale, first);
  }
  s += ']';
}

Json vec3(const Eigen::Vector3d& v) {
  Json j = Json::array();
  for (int c = 0; c < 3; ++c) j.push(Json::number(std::round(v(c) * 1e4) / 1e4));
  return j;
}

bool any_finite(const std::vector<Eigen::Vector3d>& v) {
  for (const Eigen::Vector3d& p : v)
    if (p.allFinite()) return true;
  return false;
}

// '<' escaped so that no "</script" can end the data block early.
std::string script_safe(const std::string& json) {
  std::string out;
  out.reserve(json.size());
  for (char c : json) {
    if (c == '<') {
      out += "\\u003c";
    } else {
      out += c;
    }
  }
  return out;
}

}  // namespace

std::string view_data_json(const ViewInput& in, const ViewFrames& f, const ViewRmse& rmse,
                           const ViewOptions& opt) {
  const bool arm = in.mode == ViewMode::kArm;
  Json meta = Json::object();
  meta.set("mode", Json::string(to_string(in.mode)));
  meta.set("title", Json::string(opt.title));
  meta.set("estimate", Json::string(in.estimate_path));
  meta.set("recording", Json::string(in.recording_dir));
  meta.set("dt_s", Json::number(f.dt_s));
  meta.set("frames", Json::number(static_cast<double>(f.count)));
  Json labels = Json::array();
  labels.push(Json::string(arm ? "upper arm unit" : "tag"));
  if (arm) labels.push(Json::string("forearm unit"));
  meta.set("labels", labels);
  Json anchors = Json::array();
  for (const ViewAnchor& a : in.anchors) {
    Json j = Json::object();
    j.set("id", Json::number(static_cast<double>(a.id)));
    j.set("p", vec3(a.p_nav_m));
    anchors.push(j);
  }
  meta.set("anchors", anchors);
  meta.set("shoulder", in.has_shoulder ? vec3(in.shoulder_nav_m) : Json());
  if (rmse.samples > 0) {
    Json r = Json::array();
    for (const double* cm : {rmse.a_cm, rmse.b_cm}) {
      if (cm == rmse.b_cm && !arm) break;
      Json axes = Json::array();
      for (int c = 0; c < 3; ++c) axes.push(Json::number(std::round(cm[c] * 1e4) / 1e4));
      r.push(axes);
    }
    meta.set("rmse_cm", r);
    meta.set("rmse_samples", Json::number(static_cast<double>(rmse.samples)));
  }
  std::string s = meta.dump();
  s.pop_back();  // the closing brace: the start time (UNIX seconds need %.6f) and the frames follow
  char t0[64];
  std::snprintf(t0, sizeof t0, ",\"t0_s\":%.6f", f.t0_s);
  s += t0;
  append_points(s, "est", f.est_a, arm ? &f.est_b : nullptr, 1e4);
  if (any_finite(f.ref_a)) {
    append_points(s, "ref", f.ref_a, arm ? &f.ref_b : nullptr, 1e4);
  } else {
    s += ",\"ref\":null";
  }
  if (!arm) append_points<Eigen::Vector4d>(s, "q", f.est_q, nullptr, 1e3);
  s += '}';
  return script_safe(s);
}

std::string view_page_html(const ViewInput& in, const ViewFrames& f, const ViewRmse& rmse,
                           const ViewOptions& opt) {
  const std::string title = xml_escape(opt.title);
  std::string h;
  h += "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n<title>";
  h += title;
  h += "</title>\n<style>\n";
  h += viewer_css();
  h += "</style>\n</head>\n<body>\n<header><h1>";
  h += title;
  h += "</h1><p id=\"bracelet-info\"></p></header>\n";
  h += "<canvas id=\"bracelet-scene\" width=\"800\" height=\"500\"></canvas>\n";
  h += "<div id=\"bracelet-controls\"><button id=\"bracelet-play\" type=\"button\">Play</button>";
  h += "<input id=\"bracelet-slider\" type=\"range\" min=\"0\" max=\"0\" value=\"0\">";
  h += "<span id=\"bracelet-time\"></span><label>speed <select id=\"bracelet-speed\">";
  for (const char* sp : {"0.25", "0.5", "1", "2", "4"})
    h += std::string("<option value=\"") + sp + "\"" + (std::string(sp) == "1" ? " selected" : "") +
         ">" + sp + "x</option>";
  h += "</select></label><label>view <select id=\"bracelet-view\"><option value=\"near\">near"
       "</option><option value=\"room\">room</option></select></label></div>\n";
  h += "<canvas id=\"bracelet-errors\" width=\"800\" height=\"180\"></canvas>\n";
  h += "<p id=\"bracelet-help\">Drag to turn the view, wheel to zoom, double-click to reset; space "
       "plays and pauses, the arrow keys step. The page URL's #t=SECONDS opens at that time, "
       "#view=room (or near) with that view, #play=1 playing, e.g. view.html#t=20&view=room.</p>\n";
  h += "<pre id=\"bracelet-error-log\" hidden></pre>\n<pre id=\"bracelet-status\" hidden></pre>\n";
  h += "<script type=\"application/json\" id=\"bracelet-data\">";
  h += view_data_json(in, f, rmse, opt);
  h += "</script>\n<script>\n";
  h += viewer_js();
  h += "</script>\n</body>\n</html>\n";
  return h;
}

}  // namespace bracelet::hostsim::view
