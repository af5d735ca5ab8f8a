// assets.h (console-internal) — the page's files, compiled into pace-console from client/console/web/ by
// embed_assets.cmake, so the binary serves its page without a path to the source tree.
#pragma once

#include <cstddef>

namespace pace::console::internal {

struct Asset {
  const char* path;          // URL path, e.g. "/console.js"
  const char* content_type;  // e.g. "text/javascript; charset=utf-8"
  const char* body;
};

extern const Asset kAssets[];
extern const size_t kAssetCount;

}  // namespace pace::console::internal
