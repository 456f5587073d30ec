// Linked into every executable of the TEXEL_SANITIZE build only (see CMakeLists.txt).
//
// Mesa's EGL unloads its DRI driver (swrast_dri.so: llvmpipe) in eglTerminate and loads it again for
// the next context. What the driver keeps for the process's life (caches it frees only at exit, if at
// all) is then reachable from nowhere, and LeakSanitizer, which scans and symbolises at exit, reports it
// as leaked from "<unknown module>": no suppression can name it (every GL test with two contexts
// failed so). This dlclose keeps DRI drivers loaded until exit, so that memory stays reachable from
// their globals; every other dlclose goes through unchanged.
#include <dlfcn.h>
#include <link.h>

#include <cstring>

extern "C" int dlclose(void* handle) {
  static const auto next = reinterpret_cast<int (*)(void*)>(dlsym(RTLD_NEXT, "dlclose"));
  link_map* map = nullptr;
  if (dlinfo(handle, RTLD_DI_LINKMAP, &map) == 0 && map && map->l_name && std::strstr(map->l_name, "_dri.so"))
    return 0;
  return next(handle);
}
