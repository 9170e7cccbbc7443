#include "http_server.h"

#include <csignal>
#include <sstream>

#include "connection.h"

namespace tessera {

namespace asio = boost::asio;
using tcp = asio::ip::tcp;

namespace {

void accept(ServerState& s);

void acceptLater(ServerState& s) {  // out of descriptors: try again soon, not in a busy loop
  auto timer = std::make_shared<asio::steady_timer>(s.io, std::chrono::milliseconds(50));
  timer->async_wait([&s, timer](boost::system::error_code) { accept(s); });
}

void accept(ServerState& s) {
  s.acceptor.async_accept([&s](boost::system::error_code ec, tcp::socket socket) {
    if (ec == asio::error::operation_aborted || !s.acceptor.is_open()) return;
    if (ec) return acceptLater(s);
    boost::system::error_code addressError;
    const auto endpoint = socket.remote_endpoint(addressError);
    if (addressError) return accept(s);
    std::string address = endpoint.address().to_string();
    if (endpoint.address().is_v6() && endpoint.address().to_v6().is_v4_mapped())
      address = endpoint.address().to_v6().to_v4().to_string();
    const auto mine = s.connectionsByClient.find(address);
    const bool full = s.connections >= s.limits.maxConnections;
    if (full || (mine != s.connectionsByClient.end() && mine->second >= s.limits.maxConnectionsPerClient)) {
      ++s.refusedConnections;
      writeNow(socket, refusalText(503, "Service Unavailable", "unavailable",
                                   full ? std::to_string(s.limits.maxConnections) + " connections are open already"
                                        : std::to_string(s.limits.maxConnectionsPerClient) +
                                              " connections are open from your address already"));
      boost::system::error_code ignored;
      socket.close(ignored);
    } else {
      std::make_shared<Connection>(s, std::move(socket), address)->start();
    }
    accept(s);
  });
}

}  // namespace

HttpServer::HttpServer(const Router& router, const Gate& gate, EventStreams& streams, const HttpLimits& limits)
    : state_(std::make_unique<ServerState>(router, gate, streams, limits)) {}

HttpServer::~HttpServer() {
  stop();
  state_->handlers.join();
  state_->uploads.join();
}

bool HttpServer::bind(const std::string& host, int port, std::string& error) {
  boost::system::error_code ec;
  tcp::resolver resolver(state_->io);
  const auto results = resolver.resolve(host, std::to_string(port), tcp::resolver::passive | tcp::resolver::numeric_service, ec);
  if (ec || results.empty()) {
    error = "cannot resolve " + host + ": " + ec.message();
    return false;
  }
  const tcp::endpoint endpoint = *results.begin();
  auto& a = state_->acceptor;
  if (a.open(endpoint.protocol(), ec) || a.set_option(asio::socket_base::reuse_address(true), ec) ||
      a.bind(endpoint, ec) || a.listen(asio::socket_base::max_listen_connections, ec)) {
    error = ec.message();
    boost::system::error_code ignored;
    a.close(ignored);
    return false;
  }
  return true;
}

void HttpServer::run() {
  asio::signal_set signals(state_->io, SIGINT, SIGTERM);
  signals.async_wait([this](boost::system::error_code ec, int) {
    if (!ec) stop();
  });
  accept(*state_);
  state_->io.run();
  // No handler may outlive what it uses (the scheduler, the quotas): queued
  // ones are dropped, running ones finish here.
  state_->handlers.stop();
  state_->uploads.stop();
  state_->handlers.join();
  state_->uploads.join();
}

void HttpServer::stop() {
  asio::post(state_->io, [s = state_.get()] {
    boost::system::error_code ec;
    s->acceptor.close(ec);
    s->io.stop();
  });
}

std::string HttpServer::metricsText() const {
  const ServerState& s = *state_;
  std::ostringstream out;
  out << "# HELP tessera_http_connections Open HTTP connections.\n# TYPE tessera_http_connections gauge\n"
      << "tessera_http_connections " << s.connections.load() << "\n"
      << "# HELP tessera_http_event_streams Open event streams.\n# TYPE tessera_http_event_streams gauge\n"
      << "tessera_http_event_streams " << s.streamsOpen.load() << "\n"
      << "# HELP tessera_http_uploads Uploads being validated or waiting for a validation.\n"
      << "# TYPE tessera_http_uploads gauge\n"
      << "tessera_http_uploads " << s.uploadsWaiting.load() << "\n"
      << "# HELP tessera_http_requests_total Requests read.\n# TYPE tessera_http_requests_total counter\n"
      << "tessera_http_requests_total " << s.requests.load() << "\n"
      << "# HELP tessera_http_refused_total Connections and requests refused by a limit.\n"
      << "# TYPE tessera_http_refused_total counter\n"
      << "tessera_http_refused_total{limit=\"connections\"} " << s.refusedConnections.load() << "\n"
      << "tessera_http_refused_total{limit=\"request\"} " << s.limitRefusals.load() << "\n"
      << "# HELP tessera_http_dropped_total Clients dropped: too slow to send or to read.\n"
      << "# TYPE tessera_http_dropped_total counter\n"
      << "tessera_http_dropped_total{reason=\"slow\"} " << s.slowDropped.load() << "\n"
      << "tessera_http_dropped_total{reason=\"stream_unread\"} " << s.streamsDropped.load() << "\n";
  return out.str();
}

}  // namespace tessera
