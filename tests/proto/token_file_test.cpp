// The token file format shared by the server, the worker and the CLI
// (proto/token_file.h): a file one of them reads differently from the others
// is a worker locked out, or a token taken for another's scope.
#include <stdexcept>

#include <gtest/gtest.h>

#include "token_file.h"

namespace tessera {
namespace {

TEST(TokenFile, LinesWithScopesCommentsAndBlanks) {
  const auto lines = parseTokenLines(
      "# farm tokens\n\n  aaaaaaaaaaaaaaaa   view  # the page\nbbbbbbbbbbbbbbbbbbbb\ncccccccccccccccc submit\n");
  ASSERT_EQ(lines.size(), 3u);
  EXPECT_EQ(lines[0].token, "aaaaaaaaaaaaaaaa");
  EXPECT_EQ(lines[0].scope, "view");
  EXPECT_EQ(lines[0].line, 3);
  EXPECT_EQ(lines[1].token, "bbbbbbbbbbbbbbbbbbbb");
  EXPECT_EQ(lines[1].scope, "");
  EXPECT_EQ(lines[2].scope, "submit");
  EXPECT_EQ(lines[2].line, 5);
}

TEST(TokenFile, RefusesShortTokensExtraWordsAndEmptyFiles) {
  try {
    parseTokenLines("aaaaaaaaaaaaaaaa\nshort\n");
    FAIL() << "a short token passed";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("line 2"), std::string::npos) << e.what();
  }
  EXPECT_THROW(parseTokenLines("aaaaaaaaaaaaaaaa view extra\n"), std::invalid_argument);
  EXPECT_THROW(parseTokenLines("# only a comment\n\n"), std::invalid_argument);
  EXPECT_THROW(readTokenFile("/nonexistent/tessera/tokens"), std::invalid_argument);
}

TEST(TokenFile, CarriageReturnsDoNotBecomePartOfTheToken) {
  const auto lines = parseTokenLines("aaaaaaaaaaaaaaaa submit\r\n");
  ASSERT_EQ(lines.size(), 1u);
  EXPECT_EQ(lines[0].token, "aaaaaaaaaaaaaaaa");
  EXPECT_EQ(lines[0].scope, "submit");
}

}  // namespace
}  // namespace tessera
