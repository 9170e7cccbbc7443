// tessera-worker: the tile worker of the render service, and (as
// `tessera-worker render`) the offline renderer on the same code path.
#include <cstdio>
#include <cstring>
#include <exception>
#include <string>

#include <unistd.h>

#include "render/errors.h"
#include "arguments.h"
#include "pipe_worker.h"
#include "render_command.h"
#include "validate_command.h"

int main(int argc, char** argv) {
  try {
    if (argc >= 2 && std::strcmp(argv[1], "render") == 0) return tessera::runRenderCommand(argc, argv);
    if (argc >= 2 && std::strcmp(argv[1], "validate") == 0) return tessera::runValidateCommand(argc, argv);
    if (argc >= 2 && (std::strcmp(argv[1], "--help") == 0 || std::strcmp(argv[1], "-h") == 0)) {
      tessera::printRenderUsage();
      std::fprintf(stderr, "       tessera-worker --server URL [--threads N] [--token-file FILE]   (tile worker)\n");
      return 0;
    }
    const tessera::Arguments args(argc, argv, 1, {"--server", "--data", "--threads", "--worker-id", "--token-file", "--cache", "--queue"},
                                  {"--pipe"});
    if (args.has("--pipe")) {
      // Embedded mode: spawned by tessera-server, frames on stdin/stdout.
      tessera::PipeWorkerOptions o;
      o.dataDir = args.get("--data", "");
      if (o.dataDir.empty()) throw tessera::InputError("command line", "--pipe needs --data DIR");
      o.workerId = args.get("--worker-id", "worker-" + std::to_string(getpid()));
      o.threads = int(args.getInt("--threads", 0, 0, 4096));
      return tessera::runPipeWorker(o);
    }
    std::fprintf(stderr, "tessera-worker: the networked tile worker (--server URL, farm mode) is not available in "
                         "this build yet; embedded workers are started by tessera-server (--pipe)\n");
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
