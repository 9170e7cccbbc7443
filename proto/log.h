#pragma once
// The one log format of tessera-server and tessera-worker: a line per event
// with its time (UTC, milliseconds), level, program and message, then the
// fields that say what it is about (job, task, worker). As text:
//   2026-12-23T21:40:00.123Z WARN tessera-server: killing it; worker=local-1 task=j1/0/3
// or, with --log-format json, one JSON object a line:
//   {"time":"...","level":"warn","program":"tessera-server","msg":"...","worker":"local-1"}
// Lines below the level set (--log-level) are dropped. The defaults come
// from TESSERA_LOG_FORMAT and TESSERA_LOG_LEVEL, which the server also sets
// for the workers it starts, so their lines (on its stderr) match its own.
#include <optional>
#include <string>
#include <utility>
#include <vector>

namespace tessera::logging {

enum class Level { Debug = 0, Info = 1, Warn = 2, Error = 3 };
enum class Format { Text, Json };

using Fields = std::vector<std::pair<std::string, std::string>>;

// false for a name that is not debug|info|warn|error (text|json).
bool parseLevel(const std::string& name, Level& out);
bool parseFormat(const std::string& name, Format& out);

// Called once at start; `program` names the binary in every line.
void configure(const std::string& program, Level minimum, Format format);
// The level and format of TESSERA_LOG_LEVEL / TESSERA_LOG_FORMAT (info, text
// when unset or unknown), for configure's defaults.
Level levelFromEnvironment();
Format formatFromEnvironment();
// configure() from the values of --log-level and --log-format (nullopt:
// the environment's); throws std::invalid_argument naming the flag at fault.
void configureFromFlags(const std::string& program, const std::optional<std::string>& level,
                        const std::optional<std::string>& format);
// Sets those variables to the configured values (for child processes).
void exportToEnvironment();

void write(Level level, const std::string& message, const Fields& fields = {});
inline void debug(const std::string& m, const Fields& f = {}) { write(Level::Debug, m, f); }
inline void info(const std::string& m, const Fields& f = {}) { write(Level::Info, m, f); }
inline void warn(const std::string& m, const Fields& f = {}) { write(Level::Warn, m, f); }
inline void error(const std::string& m, const Fields& f = {}) { write(Level::Error, m, f); }

// One line as write() prints it, without the newline (for the tests).
std::string formatLine(Format format, const std::string& time, Level level, const std::string& program,
                       const std::string& message, const Fields& fields);

}  // namespace tessera::logging
