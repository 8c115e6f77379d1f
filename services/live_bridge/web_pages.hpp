// The built-in web page's files (services/live_bridge/web/), embedded at
// build time by embed_web.cmake: "/" (index.html) and "/app.js".
#pragma once

#include <vector>

#include "services/live_bridge/ws_server.hpp"

namespace omnislam::live {

std::vector<Page> web_pages();

}  // namespace omnislam::live
