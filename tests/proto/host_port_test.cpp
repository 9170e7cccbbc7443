// HOST[:PORT] with IPv6 in brackets, shared by the Redis and server URLs.
#include "host_port.h"

#include <gtest/gtest.h>

namespace tessera {
namespace {

TEST(HostPort, SplitsNamesIpv4AndBracketedIpv6) {
  const auto named = splitHostPort("redis-host:6380");
  ASSERT_TRUE(named);
  EXPECT_EQ(named->host, "redis-host");
  EXPECT_EQ(named->port, "6380");
  const auto bare = splitHostPort("10.0.0.1");
  ASSERT_TRUE(bare);
  EXPECT_EQ(bare->host, "10.0.0.1");
  EXPECT_FALSE(bare->port);
  const auto v6 = splitHostPort("[2001:db8::2]:8080");
  ASSERT_TRUE(v6);
  EXPECT_EQ(v6->host, "2001:db8::2");
  EXPECT_EQ(v6->port, "8080");
  for (const char* bad : {"[::1", "[]:80", "[::1]80", "[::1]x"}) EXPECT_FALSE(splitHostPort(bad)) << bad;
}

// Found by fuzz_redis_wire: "redis://:[:1]x:3" took ":[:1]x" for a host,
// which joinHostPort wrote as "[:[:1]x]:3", a URL that no longer parsed.
TEST(HostPort, BracketsInsideAHostAreRefused) {
  for (const char* bad : {":[:1]x:3", "a]b:80", "a[b", "[[::1]:80", "x]"}) EXPECT_FALSE(splitHostPort(bad)) << bad;
}

TEST(HostPort, PortsAreOneTo65535) {
  EXPECT_EQ(parsePort("1"), 1);
  EXPECT_EQ(parsePort("65535"), 65535);
  for (const char* bad : {"", "0", "65536", "80x", "-1", " 80"}) EXPECT_FALSE(parsePort(bad)) << bad;
}

TEST(HostPort, JoinIsWhatSplitReadsBack) {
  for (const auto& [host, port] : {std::pair<std::string, int>{"10.0.0.1", 6379}, {"::1", 8080}, {"render", 80}}) {
    const auto hp = splitHostPort(joinHostPort(host, port));
    ASSERT_TRUE(hp) << host;
    EXPECT_EQ(hp->host, host);
    EXPECT_EQ(parsePort(*hp->port), port);
  }
  EXPECT_EQ(joinHostPort("::1", 6379), "[::1]:6379");
}

}  // namespace
}  // namespace tessera
