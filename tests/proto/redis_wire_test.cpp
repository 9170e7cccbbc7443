// redis://HOST:PORT[/DB] as the server's --queue and the worker's --queue take it.
#include "redis_wire.h"

#include <gtest/gtest.h>

namespace tessera::redis {
namespace {

TEST(RedisUrl, HostPortAndDatabase) {
  const Address a = parseUrl("redis://10.0.0.1:6380/2");
  EXPECT_EQ(a.host, "10.0.0.1");
  EXPECT_EQ(a.port, 6380);
  EXPECT_EQ(a.db, 2);
  const Address defaults = parseUrl("redis://redis-host");
  EXPECT_EQ(defaults.host, "redis-host");
  EXPECT_EQ(defaults.port, 6379);
  EXPECT_EQ(defaults.db, 0);
}

TEST(RedisUrl, BracketedIpv6KeepsItsColons) {
  const Address a = parseUrl("redis://[::1]:6390/3");
  EXPECT_EQ(a.host, "::1");
  EXPECT_EQ(a.port, 6390);
  EXPECT_EQ(a.db, 3);
  const Address noPort = parseUrl("redis://[2001:db8::2]");
  EXPECT_EQ(noPort.host, "2001:db8::2");
  EXPECT_EQ(noPort.port, 6379);
}

TEST(RedisUrl, RefusesWhatItCannotRead) {
  for (const char* url : {"http://x:6379", "redis://x:0", "redis://x:65536", "redis://x:63a", "redis://x:",
                          "redis://x:6379/", "redis://x:6379/-1", "redis://[::1", "redis://[]:6379",
                          "redis://[::1]6379", "redis://[::1]:"})
    EXPECT_THROW(parseUrl(url), std::invalid_argument) << url;
}

TEST(RedisUrl, FormatReadsBackTheSameAddress) {
  for (const char* url : {"redis://10.0.0.1:6380/2", "redis://[::1]:6390", "redis://host:6379"}) {
    const Address a = parseUrl(url);
    EXPECT_EQ(formatUrl(a), url);
    const Address back = parseUrl(formatUrl(a));
    EXPECT_EQ(back.host, a.host);
    EXPECT_EQ(back.port, a.port);
    EXPECT_EQ(back.db, a.db);
  }
}

}  // namespace
}  // namespace tessera::redis
