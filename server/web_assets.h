// The web page's files (server/web/), embedded into viabd at build time by
// server/web/embed.cmake: nothing is read from disk or fetched at run time, so the FROM-scratch
// image and the .deb serve the page as built.
#ifndef VIAB_SERVER_WEB_ASSETS_H_
#define VIAB_SERVER_WEB_ASSETS_H_

#include <cstddef>

#include "absl/strings/string_view.h"

namespace viab::server {

struct WebAsset {
  const char* path;          // "/web/app.js"
  const char* content_type;  // "text/javascript; charset=utf-8"
  const unsigned char* data;
  size_t size;
};

// nullptr when no embedded file has this path.
const WebAsset* FindWebAsset(absl::string_view path);

}  // namespace viab::server

#endif  // VIAB_SERVER_WEB_ASSETS_H_
