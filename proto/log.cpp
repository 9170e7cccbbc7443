#include "log.h"

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <mutex>
#include <stdexcept>

namespace tessera::logging {

namespace {

struct Settings {
  std::string program = "tessera";
  Level minimum = Level::Info;
  Format format = Format::Text;
};

Settings& settings() {
  static Settings s{"tessera", levelFromEnvironment(), formatFromEnvironment()};
  return s;
}

std::mutex& lineMutex() {
  static std::mutex m;
  return m;
}

const char* levelName(Level l) {
  switch (l) {
    case Level::Debug: return "debug";
    case Level::Info: return "info";
    case Level::Warn: return "warn";
    case Level::Error: return "error";
  }
  return "info";
}

std::string upper(const char* s) {
  std::string out(s);
  for (char& c : out) c = char(c - 'a' + 'A');
  return out;
}

void appendJsonString(std::string& out, const std::string& s) {
  out += '"';
  for (unsigned char c : s) {
    switch (c) {
      case '"': out += "\\\""; break;
      case '\\': out += "\\\\"; break;
      case '\n': out += "\\n"; break;
      case '\r': out += "\\r"; break;
      case '\t': out += "\\t"; break;
      default:
        if (c < 0x20) {
          char buf[8];
          std::snprintf(buf, sizeof buf, "\\u%04x", c);
          out += buf;
        } else {
          out += char(c);
        }
    }
  }
  out += '"';
}

// A text field's value is quoted only where a space or quote would split it.
std::string textValue(const std::string& v) {
  if (!v.empty() && v.find_first_of(" \"=\n") == std::string::npos) return v;
  std::string out;
  appendJsonString(out, v);
  return out;
}

std::string now() {
  const auto t = std::chrono::system_clock::now();
  const std::time_t seconds = std::chrono::system_clock::to_time_t(t);
  const int ms = int(std::chrono::duration_cast<std::chrono::milliseconds>(t.time_since_epoch()).count() % 1000);
  std::tm utc{};
  gmtime_r(&seconds, &utc);
  char buf[40];
  std::snprintf(buf, sizeof buf, "%04d-%02d-%02dT%02d:%02d:%02d.%03dZ", utc.tm_year + 1900, utc.tm_mon + 1, utc.tm_mday,
                utc.tm_hour, utc.tm_min, utc.tm_sec, ms);
  return buf;
}

}  // namespace

bool parseLevel(const std::string& name, Level& out) {
  for (Level l : {Level::Debug, Level::Info, Level::Warn, Level::Error})
    if (name == levelName(l)) {
      out = l;
      return true;
    }
  return false;
}

bool parseFormat(const std::string& name, Format& out) {
  if (name == "text") out = Format::Text;
  else if (name == "json") out = Format::Json;
  else return false;
  return true;
}

Level levelFromEnvironment() {
  Level l = Level::Info;
  if (const char* v = std::getenv("TESSERA_LOG_LEVEL")) parseLevel(v, l);
  return l;
}

Format formatFromEnvironment() {
  Format f = Format::Text;
  if (const char* v = std::getenv("TESSERA_LOG_FORMAT")) parseFormat(v, f);
  return f;
}

void configure(const std::string& program, Level minimum, Format format) {
  std::lock_guard<std::mutex> lock(lineMutex());
  settings() = Settings{program, minimum, format};
}

void configureFromFlags(const std::string& program, const std::optional<std::string>& levelName,
                        const std::optional<std::string>& formatName) {
  Level level = levelFromEnvironment();
  Format format = formatFromEnvironment();
  if (levelName && !parseLevel(*levelName, level))
    throw std::invalid_argument("--log-level must be debug, info, warn or error");
  if (formatName && !parseFormat(*formatName, format)) throw std::invalid_argument("--log-format must be text or json");
  configure(program, level, format);
}

void exportToEnvironment() {
  const Settings s = settings();
  ::setenv("TESSERA_LOG_LEVEL", levelName(s.minimum), 1);
  ::setenv("TESSERA_LOG_FORMAT", s.format == Format::Json ? "json" : "text", 1);
}

std::string formatLine(Format format, const std::string& time, Level level, const std::string& program,
                       const std::string& text, const Fields& fields) {
  std::string message = text;
  while (!message.empty() && (message.back() == '\n' || message.back() == ' ')) message.pop_back();
  std::string out;
  if (format == Format::Json) {
    out = "{\"time\":";
    appendJsonString(out, time);
    out += ",\"level\":";
    appendJsonString(out, levelName(level));
    out += ",\"program\":";
    appendJsonString(out, program);
    out += ",\"msg\":";
    appendJsonString(out, message);
    for (const auto& [key, value] : fields) {
      out += ',';
      appendJsonString(out, key);
      out += ':';
      appendJsonString(out, value);
    }
    out += '}';
    return out;
  }
  out = time + " " + upper(levelName(level)) + " " + program + ": " + message;
  std::string::size_type nl;
  while ((nl = out.find('\n')) != std::string::npos) out.replace(nl, 1, " ");  // one event, one line
  if (!fields.empty()) {
    out += ';';
    for (const auto& [key, value] : fields) out += " " + key + "=" + textValue(value);
  }
  return out;
}

void write(Level level, const std::string& message, const Fields& fields) {
  std::lock_guard<std::mutex> lock(lineMutex());
  const Settings& s = settings();
  if (level < s.minimum) return;
  const std::string line = formatLine(s.format, now(), level, s.program, message, fields) + "\n";
  std::fwrite(line.data(), 1, line.size(), stderr);
  std::fflush(stderr);
}

}  // namespace tessera::logging
