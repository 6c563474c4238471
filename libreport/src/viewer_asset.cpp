// The 3D viewer's script, built by esbuild from libreport/viewer at build time and placed in the
// library's read-only data (GRIDWALK_VIEWER_JS names the bundle).
#include "gridwalk/report/report.hpp"

#ifdef GRIDWALK_VIEWER_JS
asm(".section .rodata\n"
    ".global gridwalk_viewer_js_begin\n"
    ".type gridwalk_viewer_js_begin, @object\n"
    "gridwalk_viewer_js_begin:\n"
    ".incbin \"" GRIDWALK_VIEWER_JS
    "\"\n"
    ".global gridwalk_viewer_js_end\n"
    ".type gridwalk_viewer_js_end, @object\n"
    "gridwalk_viewer_js_end:\n"
    ".byte 0\n"
    ".previous\n");
extern "C" const char gridwalk_viewer_js_begin[];
extern "C" const char gridwalk_viewer_js_end[];
#endif

namespace gridwalk::report {

std::string_view viewer_script() {
#ifdef GRIDWALK_VIEWER_JS
  return std::string_view(
      gridwalk_viewer_js_begin,
      static_cast<std::size_t>(gridwalk_viewer_js_end - gridwalk_viewer_js_begin));
#else
  return {};
#endif
}

}  // namespace gridwalk::report
