// The one log format (proto/log.h): what operators grep and what a log
// shipper parses. A line that broke in two, or JSON that does not parse,
// loses the event.
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "log.h"

namespace tessera::logging {
namespace {

const char* kTime = "2026-12-23T21:40:00.123Z";

TEST(Log, TextLineHasTimeLevelProgramMessageAndFields) {
  EXPECT_EQ(formatLine(Format::Text, kTime, Level::Warn, "tessera-server", "silent for 30 s: killing it",
                       {{"worker", "local-1"}, {"task", "j1/0/3"}}),
            "2026-12-23T21:40:00.123Z WARN tessera-server: silent for 30 s: killing it; worker=local-1 task=j1/0/3");
}

TEST(Log, TextKeepsOneEventOnOneLine) {
  const std::string line = formatLine(Format::Text, kTime, Level::Error, "p", "first\nsecond\n", {{"why", "a b"}});
  EXPECT_EQ(line.find('\n'), std::string::npos) << line;
  EXPECT_NE(line.find("first second; why=\"a b\""), std::string::npos) << line;
}

TEST(Log, JsonLineParsesWithEveryField) {
  const std::string message = "quote \" backslash \\ tab \t control \x01 newline\n";
  const std::string line =
      formatLine(Format::Json, kTime, Level::Info, "tessera-worker", message, {{"job", "j42"}, {"worker", "w\"1"}});
  EXPECT_EQ(line.find('\n'), std::string::npos);
  const nlohmann::json j = nlohmann::json::parse(line);
  EXPECT_EQ(j["time"], kTime);
  EXPECT_EQ(j["level"], "info");
  EXPECT_EQ(j["program"], "tessera-worker");
  EXPECT_EQ(j["msg"], "quote \" backslash \\ tab \t control \x01 newline");
  EXPECT_EQ(j["job"], "j42");
  EXPECT_EQ(j["worker"], "w\"1");
}

TEST(Log, LevelsAndFormatsParseOnlyTheirNames) {
  Level l = Level::Info;
  EXPECT_TRUE(parseLevel("debug", l));
  EXPECT_EQ(l, Level::Debug);
  EXPECT_TRUE(parseLevel("error", l));
  EXPECT_EQ(l, Level::Error);
  EXPECT_FALSE(parseLevel("WARN", l));
  EXPECT_FALSE(parseLevel("verbose", l));
  Format f = Format::Text;
  EXPECT_TRUE(parseFormat("json", f));
  EXPECT_EQ(f, Format::Json);
  EXPECT_FALSE(parseFormat("yaml", f));
}

}  // namespace
}  // namespace tessera::logging
