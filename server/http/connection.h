#pragma once
// One client connection: reads requests with Beast's parser under the limits
// of HttpLimits (header bytes and count, body size per route, deadlines for
// the first byte, the headers, the body and the answer), hands them to the
// router's handlers on a pool, writes the answers, keeps the connection
// alive, or turns into an event stream. Runs on the event loop's thread only.
#include <atomic>
#include <deque>
#include <map>
#include <memory>
#include <optional>
#include <string>

#include <boost/asio.hpp>
#include <boost/beast/core.hpp>
#include <boost/beast/http.hpp>

#include "file_window.h"
#include "gate.h"
#include "limits.h"
#include "router.h"
#include "sse.h"

namespace tessera {

// What the server's connections share. Counters are atomics (metrics read
// them from handler threads); the per-address maps only on the loop thread.
struct ServerState {
  ServerState(const Router& r, const Gate& g, EventStreams& s, const HttpLimits& l)
      : router(r), gate(g), streams(s), limits(l), handlers(size_t(std::max(1, l.handlerThreads))),
        uploads(size_t(std::max(1, l.uploadThreads))) {}
  const Router& router;
  const Gate& gate;
  EventStreams& streams;
  const HttpLimits limits;
  boost::asio::io_context io{1};
  boost::asio::ip::tcp::acceptor acceptor{io};
  boost::asio::thread_pool handlers, uploads;
  std::map<std::string, int> connectionsByClient, streamsByClient;
  std::atomic<int> connections{0}, streamsOpen{0}, uploadsWaiting{0};
  std::atomic<uint64_t> requests{0}, refusedConnections{0}, slowDropped{0}, streamsDropped{0}, limitRefusals{0};
};

// Writes what the socket takes now, without waiting: the answer to a client
// being dropped, which may not read at all.
void writeNow(boost::asio::ip::tcp::socket& socket, const std::string& text);
// A whole HTTP answer carrying a JSON error, closing the connection.
std::string refusalText(int status, const char* reason, const std::string& code, const std::string& message);

class Connection : public StreamSink, public std::enable_shared_from_this<Connection> {
 public:
  Connection(ServerState& server, boost::asio::ip::tcp::socket socket, std::string address);
  ~Connection() override;
  void start();

  // StreamSink (called from the stream thread: posts to the loop).
  void push(std::string text, bool last) override;
  bool closed() const override { return closed_; }

 private:
  enum class Phase { Idle, Headers, Body, Handler, Sending, Streaming, Lingering };

  void waitForRequest();
  void readHeader();
  void onHeader(boost::beast::error_code ec);
  void readBody();
  void onBody(boost::beast::error_code ec);
  void readBodyToFile();
  void onFileBody(boost::beast::error_code ec);
  bool refusedBody(boost::beast::error_code ec);  // answers a body read's error; false if there was none
  void dispatch();
  void send(Response res);
  void onSent(boost::beast::error_code ec);
  void refuse(int status, const std::string& code, const std::string& message);
  void startStream(const Response& res);
  void queueStreamBytes(std::string bytes, bool last);
  void pumpStream();
  void watchForClose();
  void linger();
  void drain();
  void arm(int ms, Phase phase);
  void onTimeout();
  void close();

  ServerState& server_;
  boost::asio::ip::tcp::socket socket_;
  std::string address_;
  boost::asio::steady_timer timer_;
  uint64_t timerGeneration_ = 0;
  Phase phase_ = Phase::Idle;
  boost::beast::flat_buffer buffer_;
  std::optional<boost::beast::http::request_parser<boost::beast::http::string_body>> parser_;
  // Takes over from parser_ after the headers on routes whose body goes to disk.
  std::optional<boost::beast::http::request_parser<boost::beast::http::file_body>> fileParser_;
  Request request_;
  const Route* route_ = nullptr;
  bool keepAlive_ = true;
  bool bodyUnread_ = false;  // a refused request's body is still on the wire
  std::shared_ptr<boost::beast::http::response<boost::beast::http::string_body>> response_;
  std::shared_ptr<boost::beast::http::response<boost::beast::http::basic_file_body<FileWindow>>> fileResponse_;
  std::atomic<bool> closed_{false};
  bool streamCounted_ = false;
  std::deque<std::string> out_;
  size_t outBytes_ = 0;
  bool writing_ = false, lastQueued_ = false;
  char scratch_[4096];
};

}  // namespace tessera
