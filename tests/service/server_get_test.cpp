// The worker's --server URL: what it accepts, the form it hands httplib, and
// what it refuses with a reason (a URL httplib cannot use would otherwise
// surface as "the server does not answer" after the worker's patience).
#include "server_get.h"

#include <gtest/gtest.h>

#include <stdexcept>
#include <string>

namespace tessera {
namespace {

TEST(ServerUrl, HostPortAndTheFormHttplibTakes) {
  const ServerAddress a = parseServerUrl("http://10.0.0.2:8080");
  EXPECT_EQ(a.host, "10.0.0.2");
  EXPECT_EQ(a.port, 8080);
  EXPECT_EQ(a.url, "http://10.0.0.2:8080");
  EXPECT_EQ(parseServerUrl("http://render-server").url, "http://render-server:80");
}

TEST(ServerUrl, ATrailingSlashIsDropped) {
  EXPECT_EQ(parseServerUrl("http://10.0.0.2:8080/").url, "http://10.0.0.2:8080");
  EXPECT_EQ(parseServerUrl("http://host/").url, "http://host:80");
}

TEST(ServerUrl, BracketedIpv6) {
  const ServerAddress a = parseServerUrl("http://[2001:db8::2]:8080/");
  EXPECT_EQ(a.host, "2001:db8::2");
  EXPECT_EQ(a.port, 8080);
  EXPECT_EQ(a.url, "http://[2001:db8::2]:8080");
}

TEST(ServerUrl, RefusalsSayWhy) {
  const auto why = [](const std::string& url) {
    try {
      parseServerUrl(url);
    } catch (const std::invalid_argument& e) {
      return std::string(e.what());
    }
    return std::string("accepted");
  };
  EXPECT_NE(why("https://host:8443").find("TLS"), std::string::npos);
  EXPECT_NE(why("host:8080").find("no http://"), std::string::npos);
  EXPECT_NE(why("http://host:8080/api/v1").find("a path"), std::string::npos);
  EXPECT_NE(why("http://host:8080?x=1").find("a path"), std::string::npos);
  EXPECT_NE(why("http://user:pw@host:8080").find("user info"), std::string::npos);
  EXPECT_NE(why("http://::1:8080").find("brackets"), std::string::npos);
  EXPECT_NE(why("http://[::1").find("brackets"), std::string::npos);
  for (const char* url : {"http://", "http:///", "http://:8080"}) EXPECT_NE(why(url).find("no host"), std::string::npos) << url;
  for (const char* url : {"http://host:", "http://host:0", "http://host:65536", "http://host:80x", "http://[::1]:"})
    EXPECT_NE(why(url).find("port"), std::string::npos) << url;
}

}  // namespace
}  // namespace tessera
