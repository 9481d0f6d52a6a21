// The self-contained HTML page of `host-sim view`: the frames as JSON in the page, the viewer's
// script and style (viewer.js, viewer.css, compiled in), no network access.
#pragma once

#include <string>

#include "view/view_data.hpp"

namespace bracelet::hostsim::view {

/// The page's data block (JSON): mode, title, frame grid, anchors, shoulder, RMSE and the frames.
/// Positions as integers of 0.1 mm (null where a frame has none), quaternions as integers of 1e-3.
std::string view_data_json(const ViewInput& in, const ViewFrames& f, const ViewRmse& rmse,
                           const ViewOptions& opt);

/// The whole page.
std::string view_page_html(const ViewInput& in, const ViewFrames& f, const ViewRmse& rmse,
                           const ViewOptions& opt);

/// viewer.js and viewer.css as compiled in (view_assets.cpp, generated at build time).
std::string viewer_js();
std::string viewer_css();

}  // namespace bracelet::hostsim::view
