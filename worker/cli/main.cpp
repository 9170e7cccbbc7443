// tessera-worker: the tile worker of the render service, and (as
// `tessera-worker render`) the offline renderer on the same code path.
#include <cstdio>
#include <cstring>
#include <exception>
#include <string>

#include "render/errors.h"
#include "render_command.h"

int main(int argc, char** argv) {
  try {
    if (argc >= 2 && std::strcmp(argv[1], "render") == 0) return tessera::runRenderCommand(argc, argv);
    if (argc >= 2 && (std::strcmp(argv[1], "--help") == 0 || std::strcmp(argv[1], "-h") == 0)) {
      tessera::printRenderUsage();
      std::fprintf(stderr, "       tessera-worker --server URL [--threads N] [--token-file FILE]   (tile worker)\n");
      return 0;
    }
    std::fprintf(stderr, "tessera-worker: the tile-worker mode (--server URL) is not available in this build yet; "
                         "use 'tessera-worker render'\n");
    tessera::printRenderUsage();
    return 2;
  } catch (const tessera::InputError& e) {
    std::fprintf(stderr, "tessera-worker: %s\n", e.what());
    return 2;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "tessera-worker: internal error: %s\n", e.what());
    return 1;
  }
}
