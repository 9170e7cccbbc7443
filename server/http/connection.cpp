#include "connection.h"

#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cstdio>
#include <limits>

#include "range.h"
#include "reply.h"
#include "request_head.h"
#include "service_error.h"

namespace tessera {

namespace asio = boost::asio;
namespace http = boost::beast::http;
using tcp = asio::ip::tcp;

namespace {

constexpr int kLingerMs = 5000;             // reading what a refused client still sends, so it sees the answer
constexpr int kStreamSocketBuffer = 32 << 10;  // the kernel's share of an event stream's unsent bytes

int withSize(int baseMs, size_t bytes) {  // a deadline that grows by 1 s per MiB
  const long long ms = (long long)baseMs + (long long)(bytes >> 20) * 1000;
  return int(std::min<long long>(ms, 24LL * 3600 * 1000));
}

std::string lower(std::string s) {
  std::transform(s.begin(), s.end(), s.begin(), [](unsigned char c) { return char(std::tolower(c)); });
  return s;
}

std::string errorText(int status, const char* reason, const std::string& code, const std::string& message) {
  Response r;
  sendError(r, status, code, message);
  char head[256];
  std::snprintf(head, sizeof head,
                "HTTP/1.1 %d %s\r\nContent-Type: application/json\r\nX-Content-Type-Options: nosniff\r\n"
                "Content-Length: %zu\r\nConnection: close\r\n\r\n",
                status, reason, r.body.size());
  return head + r.body;
}

}  // namespace

void writeNow(tcp::socket& socket, const std::string& text) {
  boost::system::error_code ec;
  socket.non_blocking(true, ec);
  socket.write_some(asio::buffer(text), ec);
}

std::string refusalText(int status, const char* reason, const std::string& code, const std::string& message) {
  return errorText(status, reason, code, message);
}

Connection::Connection(ServerState& server, tcp::socket socket, std::string address)
    : server_(server), socket_(std::move(socket)), address_(std::move(address)), timer_(server.io) {
  ++server_.connections;
  ++server_.connectionsByClient[address_];
}

Connection::~Connection() = default;

void Connection::start() {
  boost::system::error_code ec;
  socket_.set_option(tcp::no_delay(true), ec);
  waitForRequest();
}

void Connection::waitForRequest() {
  parser_.emplace();
  fileParser_.reset();
  limitRequestParser(*parser_, server_.limits);
  request_ = Request{};
  route_ = nullptr;
  bodyUnread_ = false;
  arm(server_.limits.idleTimeoutMs, Phase::Idle);
  if (buffer_.size() > 0) {  // a pipelined request is here already
    readHeader();
    return;
  }
  socket_.async_wait(tcp::socket::wait_read, [self = shared_from_this()](boost::system::error_code ec) {
    if (self->closed_) return;
    if (ec) return self->close();
    self->readHeader();
  });
}

void Connection::readHeader() {
  arm(server_.limits.headerTimeoutMs, Phase::Headers);
  http::async_read_header(socket_, buffer_, *parser_,
                          [self = shared_from_this()](boost::beast::error_code ec, size_t) { self->onHeader(ec); });
}

void Connection::onHeader(boost::beast::error_code ec) {
  if (closed_) return;
  if (ec == http::error::end_of_stream || ec == asio::error::eof || ec == asio::error::connection_reset ||
      ec == asio::error::operation_aborted || ec == asio::error::bad_descriptor)
    return close();  // the client went away (or closed an idle connection)
  bodyUnread_ = true;  // until known otherwise: whatever follows is not read
  ++server_.requests;
  request_.clientAddress = address_;
  if (const auto refusal = readRequestHead(*parser_, ec, server_.limits, request_)) {
    if (refusal->limit) ++server_.limitRefusals;
    return refuse(refusal->status, refusal->code, refusal->message);
  }
  const auto& h = parser_->get();
  keepAlive_ = h.keep_alive();
  bodyUnread_ = !parser_->is_done();

  const Router::Match m = server_.router.match(request_.method, request_.path);
  if (!m.route) {
    Response res;
    if (!m.allowed.empty()) {
      res.setHeader("Allow", m.allowed);
      sendError(res, 405, "method_not_allowed", request_.method + " " + request_.path + ": allowed are " + m.allowed);
    } else {
      sendError(res, 404, "not_found", "no such endpoint: " + request_.method + " " + request_.path);
    }
    return send(std::move(res));
  }
  route_ = m.route;
  request_.matches = m.groups;
  Response refusal;
  if (!server_.gate.admit(request_, *route_, refusal)) return send(std::move(refusal));

  if (const auto tooLarge = checkBodyLength(*parser_, route_->options)) {
    ++server_.limitRefusals;
    return refuse(tooLarge->status, tooLarge->code, tooLarge->message);
  }
  if (!bodyUnread_) return dispatch();
  if (lower(std::string(h[http::field::expect])) == "100-continue") {
    auto text = std::make_shared<std::string>("HTTP/1.1 100 Continue\r\n\r\n");
    arm(server_.limits.sendTimeoutMs, Phase::Sending);
    asio::async_write(socket_, asio::buffer(*text), [self = shared_from_this(), text](boost::system::error_code ec, size_t) {
      if (self->closed_) return;
      if (ec) return self->close();
      self->readBody();
    });
    return;
  }
  readBody();
}

void Connection::readBody() {
  if (!route_->options.bodyFileDir.empty()) return readBodyToFile();
  const size_t limit = route_->options.maxBodyBytes;
  parser_->body_limit(limit);
  const auto length = parser_->content_length();
  arm(withSize(server_.limits.bodyTimeoutMs, length ? size_t(*length) : limit), Phase::Body);
  http::async_read(socket_, buffer_, *parser_,
                   [self = shared_from_this()](boost::beast::error_code ec, size_t) { self->onBody(ec); });
}

bool Connection::refusedBody(boost::beast::error_code ec) {
  if (!ec) return false;
  if (ec == http::error::body_limit) {
    ++server_.limitRefusals;
    const HeadRefusal tooLarge = bodyTooLarge(route_->options);
    refuse(tooLarge.status, tooLarge.code, tooLarge.message);
  } else if (ec == http::error::end_of_stream || ec == asio::error::eof || ec == asio::error::connection_reset ||
             ec == asio::error::operation_aborted) {
    close();
  } else if (ec == boost::system::errc::no_space_on_device || ec == boost::system::errc::io_error) {
    refuse(507, "storage", "the server's data disk refuses writes (" + ec.message() +
                               "): nothing of this request was stored; free space there and send it again");
  } else {
    refuse(400, "bad_request", "malformed request body (" + ec.message() + ")");
  }
  return true;
}

void Connection::onBody(boost::beast::error_code ec) {
  if (closed_ || refusedBody(ec)) return;
  bodyUnread_ = false;
  request_.body = std::move(parser_->get().body());
  dispatch();
}

// The body goes through a fixed buffer into a file of its own: what an
// upload costs in memory does not grow with its size.
void Connection::readBodyToFile() {
  static std::atomic<uint64_t> counter{0};
  request_.bodyFile = std::make_shared<BodyFile>(route_->options.bodyFileDir + "/body-" + std::to_string(getpid()) +
                                                 "-" + std::to_string(counter++));
  fileParser_.emplace(std::move(*parser_));
  boost::beast::error_code ec;
  fileParser_->get().body().open(request_.bodyFile->path.c_str(), boost::beast::file_mode::write_new, ec);
  if (ec)
    return refuse(507, "storage", "the server cannot store the upload (" + ec.message() +
                                      "): nothing of this request was stored; send it again later");
  const size_t limit = route_->options.maxBodyBytes;
  fileParser_->body_limit(limit);
  const auto length = fileParser_->content_length();
  arm(withSize(server_.limits.bodyTimeoutMs, length ? size_t(*length) : limit), Phase::Body);
  http::async_read(socket_, buffer_, *fileParser_,
                   [self = shared_from_this()](boost::beast::error_code ec, size_t) { self->onFileBody(ec); });
}

void Connection::onFileBody(boost::beast::error_code ec) {
  if (closed_) return;
  boost::beast::error_code sizeEc, closeEc;
  auto& file = fileParser_->get().body().file();
  const uint64_t size = file.size(sizeEc);
  file.close(closeEc);
  if (refusedBody(ec ? ec : closeEc)) return;
  bodyUnread_ = false;
  request_.bodyFile->size = size;
  dispatch();
}

void Connection::dispatch() {
  ++timerGeneration_;
  timer_.cancel();
  phase_ = Phase::Handler;
  auto self = shared_from_this();
  auto run = [self] {
    Response res;
    try {
      self->route_->handler(self->request_, res);
    } catch (const ServiceError& e) {
      res = Response{};
      sendError(res, e.status(), e.code(), e.what());
    } catch (const std::exception& e) {
      res = Response{};
      sendError(res, 500, "internal", e.what());
    }
    return res;
  };
  switch (route_->options.runOn) {
    case RunOn::Loop:
      send(run());
      return;
    case RunOn::Handlers:
      asio::post(server_.handlers, [self, run] {
        Response res = run();
        asio::post(self->socket_.get_executor(), [self, res = std::move(res)]() mutable { self->send(std::move(res)); });
      });
      return;
    case RunOn::Uploads: {
      const int busy = ++server_.uploadsWaiting;
      if (busy > server_.limits.uploadThreads + server_.limits.maxWaitingUploads) {
        --server_.uploadsWaiting;
        Response res;
        res.setHeader("Retry-After", "5");
        sendError(res, 503, "unavailable",
                  "the server is validating " + std::to_string(server_.limits.uploadThreads) + " uploads and has " +
                      std::to_string(server_.limits.maxWaitingUploads) + " more waiting: send this one again later");
        return send(std::move(res));
      }
      asio::post(server_.uploads, [self, run] {
        Response res = run();
        --self->server_.uploadsWaiting;
        asio::post(self->socket_.get_executor(), [self, res = std::move(res)]() mutable { self->send(std::move(res)); });
      });
      return;
    }
  }
}

void Connection::refuse(int status, const std::string& code, const std::string& message) {
  Response res;
  sendError(res, status, code, message);
  keepAlive_ = false;
  send(std::move(res));
}

void Connection::send(Response res) {
  if (closed_) return;
  if (res.stream && res.status == 200) return startStream(res);
  // A download is sent from its file (Response::filePath) through a fixed
  // buffer; everything else about the answer is the same as for bytes.
  FileWindow file;
  const bool fromFile = !res.filePath.empty() && res.status == 200;
  if (fromFile) {
    boost::beast::error_code ec;
    file.open(res.filePath.c_str(), boost::beast::file_mode::scan, ec);
    if (ec) {  // removed since the handler looked (a DELETE in between)
      res = Response{};
      sendError(res, 404, "not_found", "it was removed while the request was answered");
      return send(std::move(res));
    }
  }
  server_.gate.decorate(request_, res);
  auto head = std::make_shared<http::response<http::string_body>>();
  head->version(11);
  uint64_t size = fromFile ? file.fileSize() : res.body.size();
  if (res.rangeable && res.status == 200 && (request_.method == "GET" || request_.method == "HEAD")) {
    head->set(http::field::accept_ranges, "bytes");
    ByteRange range;
    switch (parseRange(request_.header("range"), size_t(size), range)) {
      case RangeKind::Whole:
        break;
      case RangeKind::One: {
        res.status = 206;
        boost::beast::error_code ec;
        if (fromFile)
          file.narrow(range.first, range.last - range.first + 1, ec);
        else
          res.body = res.body.substr(range.first, range.last - range.first + 1);
        head->set(http::field::content_range, "bytes " + std::to_string(range.first) + "-" +
                                                  std::to_string(range.last) + "/" + std::to_string(size));
        size = range.last - range.first + 1;
        break;
      }
      case RangeKind::Unsatisfiable: {
        Response err;
        sendError(err, 416, "range_not_satisfiable", "the range asked for lies past the " + std::to_string(size) + " bytes");
        res.status = 416;
        res.body = std::move(err.body);
        res.contentType = err.contentType;
        head->set(http::field::content_range, "bytes */" + std::to_string(size));
        size = res.body.size();
        break;
      }
    }
  }
  head->result(unsigned(res.status));
  if (!res.contentType.empty()) head->set(http::field::content_type, res.contentType);
  for (const auto& [name, value] : res.headers) head->set(name, value);
  const bool again = keepAlive_ && !bodyUnread_;
  head->keep_alive(again);
  keepAlive_ = again;
  request_.body = std::string();
  request_.bodyFile.reset();  // an upload's file, unless its handler kept it
  arm(withSize(server_.limits.sendTimeoutMs, size_t(size)), Phase::Sending);
  auto done = [self = shared_from_this()](boost::beast::error_code ec, size_t) { self->onSent(ec); };
  if (request_.method == "HEAD") {
    head->content_length(size);
  } else if (fromFile && res.status != 416) {
    fileResponse_ = std::make_shared<http::response<http::basic_file_body<FileWindow>>>(std::move(head->base()));
    boost::beast::error_code ec;
    fileResponse_->body().reset(std::move(file), ec);
    fileResponse_->prepare_payload();
    http::async_write(socket_, *fileResponse_, done);
    return;
  } else {
    head->body() = std::move(res.body);
    head->prepare_payload();
  }
  response_ = head;
  http::async_write(socket_, *response_, done);
}

void Connection::onSent(boost::beast::error_code ec) {
  response_.reset();
  fileResponse_.reset();
  if (closed_) return;
  if (ec) return close();
  if (!keepAlive_) return linger();
  waitForRequest();
}

// After an answer that closes the connection: stop sending, and read (and
// drop) what the client still sends for a while, so that closing with its
// unread bytes does not reset the connection before it read the answer.
void Connection::linger() {
  boost::system::error_code ec;
  socket_.shutdown(tcp::socket::shutdown_send, ec);
  buffer_.consume(buffer_.size());
  arm(std::min(kLingerMs, std::max(server_.limits.bodyTimeoutMs, 100)), Phase::Lingering);
  drain();
}

void Connection::drain() {
  socket_.async_read_some(asio::buffer(scratch_), [self = shared_from_this()](boost::system::error_code ec, size_t) {
    if (self->closed_) return;
    if (ec) return self->close();
    self->drain();
  });
}

void Connection::startStream(const Response& res) {
  const HttpLimits& l = server_.limits;
  int& mine = server_.streamsByClient[address_];
  if (server_.streamsOpen >= l.maxEventStreams || mine >= l.maxEventStreamsPerClient) {
    if (mine == 0) server_.streamsByClient.erase(address_);
    ++server_.limitRefusals;
    Response busy;
    busy.setHeader("Retry-After", "5");
    const bool yours = mine >= l.maxEventStreamsPerClient;
    sendError(busy, 503, "unavailable",
              (yours ? std::to_string(l.maxEventStreamsPerClient) + " event streams are open from your address already"
                     : std::to_string(l.maxEventStreams) + " event streams are open already") +
                  "; close one, or poll GET /api/v1/jobs/" + res.stream->jobId);
    return send(std::move(busy));
  }
  ++mine;
  ++server_.streamsOpen;
  streamCounted_ = true;
  ++timerGeneration_;
  timer_.cancel();
  phase_ = Phase::Streaming;
  request_.body = std::string();
  boost::system::error_code ec;
  socket_.set_option(asio::socket_base::send_buffer_size(int(std::min<size_t>(kStreamSocketBuffer, l.streamBufferBytes))), ec);

  Response head = res;
  server_.gate.decorate(request_, head);
  // Chunked, and not "Connection: close": a client closing its connection
  // then closes the stream it reads (Python's http.client keeps the socket
  // of a will-close answer open until the answer itself is closed).
  std::string text = "HTTP/1.1 200 OK\r\nContent-Type: text/event-stream\r\nTransfer-Encoding: chunked\r\n";
  for (const auto& [name, value] : head.headers) text += name + ": " + value + "\r\n";
  text += "\r\n";
  outBytes_ += text.size();
  out_.push_back(std::move(text));
  pumpStream();
  watchForClose();
  server_.streams.add(std::weak_ptr<StreamSink>(shared_from_this()), res.stream->jobId, res.stream->first);
}

void Connection::push(std::string text, bool last) {
  asio::post(socket_.get_executor(), [self = shared_from_this(), text = std::move(text), last]() mutable {
    self->queueStreamBytes(std::move(text), last);
  });
}

void Connection::queueStreamBytes(std::string bytes, bool last) {
  if (closed_ || lastQueued_) return;
  std::string framed;
  if (!bytes.empty()) {
    char size[32];
    std::snprintf(size, sizeof size, "%zx\r\n", bytes.size());
    framed = size + bytes + "\r\n";
  }
  if (last) {
    framed += "0\r\n\r\n";
    lastQueued_ = true;
  }
  outBytes_ += framed.size();
  if (outBytes_ > server_.limits.streamBufferBytes) {  // the client does not read: drop it
    ++server_.streamsDropped;
    return close();
  }
  out_.push_back(std::move(framed));
  pumpStream();
}

void Connection::pumpStream() {
  if (writing_ || closed_) return;
  if (out_.empty()) {
    if (lastQueued_) {  // watchForClose's read sees the client close; the timer ends a client that does not
      boost::system::error_code ec;
      socket_.shutdown(tcp::socket::shutdown_send, ec);
      arm(kLingerMs, Phase::Lingering);
    }
    return;
  }
  writing_ = true;
  asio::async_write(socket_, asio::buffer(out_.front()), [self = shared_from_this()](boost::system::error_code ec, size_t) {
    self->writing_ = false;
    if (self->closed_) return;
    if (ec) return self->close();
    self->outBytes_ -= self->out_.front().size();
    self->out_.pop_front();
    self->pumpStream();
  });
}

// A stream's client sends nothing; a read ends when it goes away, and gives
// the stream's place back at once.
void Connection::watchForClose() {
  socket_.async_read_some(asio::buffer(scratch_), [self = shared_from_this()](boost::system::error_code ec, size_t) {
    if (self->closed_) return;
    if (ec) return self->close();
    self->watchForClose();
  });
}

void Connection::arm(int ms, Phase phase) {
  phase_ = phase;
  const uint64_t generation = ++timerGeneration_;
  timer_.expires_after(std::chrono::milliseconds(std::max(1, ms)));
  timer_.async_wait([self = shared_from_this(), generation](boost::system::error_code ec) {
    if (ec || generation != self->timerGeneration_ || self->closed_) return;
    self->onTimeout();
  });
}

void Connection::onTimeout() {
  switch (phase_) {
    case Phase::Headers:
    case Phase::Body:
      ++server_.slowDropped;
      writeNow(socket_, errorText(408, "Request Timeout", "timeout",
                                  phase_ == Phase::Headers
                                      ? "the request's headers did not arrive within " +
                                            std::to_string(server_.limits.headerTimeoutMs) + " ms (--header-timeout-ms)"
                                      : "the request's body did not arrive in time (--body-timeout-ms)"));
      break;
    case Phase::Sending:
      ++server_.slowDropped;
      break;
    default:
      break;
  }
  close();
}

void Connection::close() {
  if (closed_) return;
  closed_ = true;
  ++timerGeneration_;
  timer_.cancel();
  boost::system::error_code ec;
  socket_.close(ec);
  out_.clear();
  --server_.connections;
  if (--server_.connectionsByClient[address_] <= 0) server_.connectionsByClient.erase(address_);
  if (streamCounted_) {
    streamCounted_ = false;
    --server_.streamsOpen;
    if (--server_.streamsByClient[address_] <= 0) server_.streamsByClient.erase(address_);
  }
}

}  // namespace tessera
