// tessera-worker: the tile worker of the render service, and (as
// `tessera-worker render`) the offline renderer on the same code path.
#include <cstdio>
#include <cstring>
#include <exception>
#include <fstream>
#include <sstream>
#include <new>
#include <string>

#include <unistd.h>

#include "redis_wire.h"
#include "log.h"
#include "render/embree_device.h"
#include "render/errors.h"
#include "render/image_io.h"
#include "arguments.h"
#include "farm_worker.h"
#include "pipe_worker.h"
#include "queue_discovery.h"
#include "token_file.h"
#include "server_get.h"
#include "render_command.h"
#include "validate_command.h"
#include "validate/asset_statistics.h"

int main(int argc, char** argv) {
  // Log lines (the service modes) in the format the server set for its
  // workers, or TESSERA_LOG_FORMAT / TESSERA_LOG_LEVEL; `render` and
  // `validate` print for a person instead.
  namespace logging = tessera::logging;
  logging::configure("tessera-worker", logging::levelFromEnvironment(), logging::formatFromEnvironment());
  try {
    if (argc >= 2 && std::strcmp(argv[1], "render") == 0) return tessera::runRenderCommand(argc, argv);
    if (argc >= 2 && std::strcmp(argv[1], "validate") == 0) return tessera::runValidateCommand(argc, argv);
    if (argc >= 2 && (std::strcmp(argv[1], "--help") == 0 || std::strcmp(argv[1], "-h") == 0)) {
      tessera::printRenderUsage();
      std::fprintf(stderr,
                   "       tessera-worker --server http://HOST:PORT [--queue redis://HOST:PORT[/DB]] [--threads N]\n"
                   "         [--cache DIR] [--cache-mb MB] [--lease-seconds S] [--token-file FILE] [--worker-id ID]\n"
                   "         [--log-level debug|info|warn|error] [--log-format text|json]\n"
                   "                                               (farm tile worker; the queue defaults to the server's)\n"
                   "       tessera-worker validate scene|probe FILE  (parse an asset, print its statistics as JSON)\n");
      return 0;
    }
    const tessera::Arguments args(argc, argv, 1,
                                  {"--server", "--data", "--threads", "--worker-id", "--token-file", "--cache",
                                   "--cache-mb", "--queue", "--lease-seconds", "--log-level", "--log-format"},
                                  {"--pipe"});
    try {
      logging::configureFromFlags("tessera-worker", args.get("--log-level"), args.get("--log-format"));
    } catch (const std::invalid_argument& e) {
      throw tessera::InputError("command line", e.what());
    }
    if (args.has("--pipe")) {
      // Embedded mode: spawned by tessera-server, frames on stdin/stdout.
      tessera::PipeWorkerOptions o;
      o.dataDir = args.get("--data", "");
      if (o.dataDir.empty()) throw tessera::InputError("command line", "--pipe needs --data DIR");
      o.workerId = args.get("--worker-id", "worker-" + std::to_string(getpid()));
      o.threads = int(args.getInt("--threads", 0, 0, 4096));
      return tessera::runPipeWorker(o);
    }
    if (auto server = args.get("--server")) {
      tessera::FarmWorkerOptions o;
      tessera::ServerAddress address;
      try {
        address = tessera::parseServerUrl(*server);
        o.serverUrl = address.url;
      } catch (const std::invalid_argument& e) {
        throw tessera::InputError("command line", std::string("--server: ") + e.what());
      }
      // Every flag is checked before the server is asked anything: a typo is
      // an exit 2 at once, not a wait for a server that may be down.
      o.cacheDir = args.get("--cache", "tessera-cache");
      o.cacheBytes = uint64_t(args.getInt("--cache-mb", 4096, 1, 1 << 24)) << 20;
      o.threads = int(args.getInt("--threads", 0, 0, 4096));
      o.leaseSeconds = args.getReal("--lease-seconds", 30.0);
      if (o.leaseSeconds <= 0) throw tessera::InputError("command line", "--lease-seconds must be > 0");
      o.workerId = args.get("--worker-id", "");
      if (auto file = args.get("--token-file")) {
        try {
          o.token = tessera::readTokenFile(*file).front().token;  // a server's file works too
        } catch (const std::invalid_argument& e) {
          throw tessera::InputError(*file, e.what());
        }
      }
      o.redisUrl = args.get("--queue", "");
      const bool fromServer = o.redisUrl.empty();
      if (fromServer) {
        o.redisUrl = tessera::queueOfServer(address, o.token);
        tessera::logging::info("joining the server's queue " + o.redisUrl);
      }
      try {
        tessera::redis::parseUrl(o.redisUrl);
      } catch (const std::invalid_argument& e) {
        if (fromServer) throw tessera::ConfigurationError("the server's queue " + o.redisUrl + ": " + e.what());
        throw tessera::InputError("command line", std::string("--queue: ") + e.what());
      }
      // A farm worker lives long, so it loads the image reader now: with a
      // broken install it stops here instead of failing the jobs it takes.
      // (An embedded worker stays lazy: tessera-server restarts a worker
      // that exits, and a job with images then fails with this message.)
      tessera::loadImageReader();
      tessera::embreeKernels();  // and a TESSERA_EMBREE_ISA it cannot honour
      return tessera::runFarmWorker(o);
    }
    std::fprintf(stderr, "tessera-worker: nothing to do: use 'render', or --server URL [--queue redis://HOST:PORT]\n");
    tessera::printRenderUsage();
    return 2;
  } catch (...) {
    return tessera::reportFailure("tessera-worker");  // validate/asset_statistics.h
  }
}
