// The cpp-httplib types motexd's headers name, declared once so that a header that only
// passes them by reference need not include <httplib.h> (only the connection loop's headers,
// http_server.h and socket_stream.h, do).
#pragma once

namespace httplib {
class Server;
struct Request;
struct Response;
class DataSink;
class ContentReader;
}   // namespace httplib
