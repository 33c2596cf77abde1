#pragma once
/// A Foxglove WebSocket server (protocol `foxglove.websocket.v1`) for watching a run live.
///
/// The server runs its own thread and `io_context`; the publishing side (the logger's
/// readers) only copies bytes into per-client queues and never waits for a client:
///
///     live::server s(cfg);          // validates cfg (std::invalid_argument naming the field)
///     auto id = s.add_channel("LeaderState", "armada::LeaderState", idl_text);
///     s.start();                    // binds and listens (std::runtime_error with address and errno text)
///     s.publish(id, log_time_ns, cdr_bytes);   // from any thread
///     s.set_time(t_ns); s.status(status_level::warning, "follower-2 missed its deadline");
///     auto st = s.stats();          // per client: sent, dropped by reason, bytes
///     s.stop();                     // or the destructor: closes every client, joins the thread
///
/// What clients see (https://github.com/foxglove/ws-protocol, docs/spec.md):
///   - `serverInfo` on connection (capability `time`, metadata), then `advertise` with every
///     channel (several messages when the schemas are large), then the last `status_history`
///     status messages; `advertise`/`unadvertise` whenever a channel is added/removed.
///   - `subscribe`/`unsubscribe` with client-chosen subscription ids; binary Message Data
///     frames: opcode 0x01, subscription id (u32 LE), log time [ns] (u64 LE), payload.
///   - binary Time frames (opcode 0x02, u64 LE [ns]) from set_time(); `status` from status().
///   - Malformed input (bad JSON, unknown op, subscribing to an unknown channel, a reused
///     subscription id, ops that need a capability this server does not offer, binary frames)
///     is answered with a `status` message of level error and the connection goes on; a
///     message over max_incoming_message_bytes closes that client (close code 1009).
///   - HTTP on the same port: GET/HEAD `/` (and `/index.html`) serve the built-in live page,
///     anything else is 404; a WebSocket upgrade is accepted on any path if it offers the
///     subprotocol `foxglove.websocket.v1` (else 400).
///
/// Rate limit: per client and channel, a message is forwarded when its log time is at least
/// 1/rate_hz after the last one forwarded on that subscription (the first always; a log time
/// earlier than the last forwarded one, e.g. a restarted run, is forwarded and restarts the
/// clock). Time frames are decimated the same way. Messages skipped this way are counted as
/// `decimated`, not as drops. A forwarded message that does not fit in the client's queue
/// (max_queue_bytes_per_client) is dropped and counted per client and channel.
///
/// The server is unauthenticated: anyone who can reach the address can watch. Keep the
/// default 127.0.0.1 unless the network is trusted.
#include <atomic>
#include <cstddef>
#include <cstdint>
#include <map>
#include <memory>
#include <span>
#include <string>
#include <string_view>
#include <vector>

namespace armada::live {

/// Settings of a live server. Checked by validate() (and by the server's constructor).
struct server_config {
  std::string address = "127.0.0.1";  ///< IPv4 or IPv6 address to listen on
  std::uint16_t port = 8765;          ///< 0: the OS picks a free port (see server::port())
  double rate_hz = 100;               ///< per client and channel, in log time; 0: no limit
  std::size_t max_queue_bytes_per_client = 8u << 20;  ///< bytes queued per client (>= 64 KiB)
  std::size_t max_incoming_message_bytes = 1u << 20;  ///< larger client messages close the client
  std::string name = "armada";        ///< serverInfo.name
  std::size_t max_channels = 1024;    ///< channels over the server's life (removed ones count)
  std::size_t status_history = 64;    ///< status messages replayed to a client that connects later
  bool event_log_channel = true;      ///< also publish status() on `armada/events` (foxglove.Log, json)
  std::map<std::string, std::string> metadata;  ///< serverInfo.metadata (rate_hz is added)
};

/// Throws std::invalid_argument naming the field and the value when `c` is unusable
/// ("live.rate_hz: must be a finite number >= 0 (got -1)").
void validate(const server_config& c);

/// Where a server listens, as given on a command line: `[ADDRESS:]PORT` (ADDRESS defaults to
/// 127.0.0.1; IPv6 in brackets: `[::1]:8765`; port 0: the OS picks one).
struct endpoint {
  std::string address = "127.0.0.1";
  std::uint16_t port = 0;
  bool loopback = true;  ///< the address is a loopback one (127.0.0.0/8, ::1)
};
/// Throws std::invalid_argument quoting the text and saying what is wrong.
endpoint parse_endpoint(std::string_view text);

/// A channel's id as clients see it in `advertise` (1, 2, ...; never reused).
using channel_id = std::uint32_t;

/// Foxglove status levels (the `level` field of a `status` message).
enum class status_level : std::uint8_t { info = 0, warning = 1, error = 2 };

/// One advertised channel.
struct channel_spec {
  std::string topic;
  std::string schema_name;             ///< e.g. "armada::LeaderState"
  std::string schema;                  ///< the schema text (the whole IDL for omgidl)
  std::string encoding = "cdr";        ///< message encoding: "cdr" or "json"
  std::string schema_encoding = "omgidl";  ///< "omgidl" or "jsonschema"
  bool rate_limited = true;            ///< false: every message is forwarded (rare events)
};

/// Counters of one client on one channel it subscribed to at some point.
struct channel_client_stats {
  channel_id channel = 0;
  std::string topic;
  std::uint64_t forwarded = 0;           ///< queued for the client (passed the rate limit and fit)
  std::uint64_t sent = 0;                ///< written to the socket
  std::uint64_t decimated = 0;           ///< skipped by the rate limit (not a drop)
  std::uint64_t dropped_queue_full = 0;  ///< passed the rate limit but did not fit in the queue
};

/// Counters of one client (connected or not: a client's entry stays after it disconnects).
struct client_stats {
  std::uint32_t id = 0;            ///< 1, 2, ... in connection order
  std::string remote;              ///< "ADDRESS:PORT" of the peer
  bool connected = false;
  std::string close_reason;        ///< why it disconnected ("" while connected)
  std::uint64_t messages_sent = 0; ///< every frame written (data, time, status, advertise, ...)
  std::uint64_t bytes_sent = 0;    ///< WebSocket payload bytes of those frames
  std::uint64_t data_sent = 0;     ///< Message Data frames written
  std::uint64_t decimated = 0;     ///< data messages skipped by the rate limit
  std::uint64_t dropped_queue_full = 0;  ///< data messages dropped: the queue was full
  std::uint64_t dropped_time = 0;        ///< Time frames dropped: the queue was full
  std::uint64_t dropped_status = 0;      ///< status broadcasts dropped: the queue was full
  std::uint64_t protocol_errors = 0;     ///< malformed client messages answered with an error status
  std::uint64_t queued_bytes = 0;        ///< bytes in its queue right now
  std::vector<channel_client_stats> channels;
};

struct server_stats {
  std::string address;
  std::uint16_t port = 0;
  double rate_hz = 0;
  std::uint64_t http_requests = 0;   ///< plain HTTP requests answered (page, 404, 400, 405)
  std::vector<client_stats> clients;
};

/// The live server. Not copyable or movable. All member functions are thread-safe.
class server {
public:
  /// Validates `c` (std::invalid_argument). Does not bind yet. With event_log_channel, the
  /// channel `armada/events` is added first (id 1).
  explicit server(server_config c);
  ~server();  ///< stop(); never throws
  server(const server&) = delete;
  server& operator=(const server&) = delete;

  /// Binds, listens and starts the server thread. Throws std::runtime_error naming the
  /// address, port and the OS error ("live: cannot listen on 127.0.0.1:8765: Address already
  /// in use"); std::logic_error if called twice.
  void start();
  /// The bound port (the configured one, or the OS's pick for 0); 0 before start().
  [[nodiscard]] std::uint16_t port() const noexcept;
  /// Closes every client (a WebSocket close frame after its queue drains, within about 1 s),
  /// stops accepting and joins the thread. Idempotent. publish() and friends do nothing after.
  void stop() noexcept;

  /// Adds a channel and advertises it to connected clients. Channels may be added before or
  /// after start(). Throws std::invalid_argument for an empty topic or an unknown encoding,
  /// std::length_error beyond max_channels.
  channel_id add_channel(const channel_spec& spec);
  /// A CDR channel carrying the type `schema_name` described by `schema_text` (OMG IDL).
  channel_id add_channel(std::string topic, std::string schema_name, std::string schema_text,
                         std::string encoding = "cdr", std::string schema_encoding = "omgidl");
  /// A JSON channel whose messages follow the JSON Schema `json_schema`.
  channel_id add_json_channel(std::string topic, std::string schema_name, std::string json_schema);
  /// Unadvertises a channel (subscriptions to it end). Unknown or removed ids are ignored.
  void remove_channel(channel_id id);

  /// Queues `payload` (log time `log_time_ns`) for every client subscribed to `id`, subject
  /// to the rate limit and each client's queue bound. Never blocks on a client. When no client
  /// subscribes to the channel it only loads an atomic (no lock, no allocation). Throws
  /// std::out_of_range for an id that add_channel() never returned.
  void publish(channel_id id, std::uint64_t log_time_ns, std::span<const std::byte> payload);
  /// Sends a Time frame (simulated time [ns]) to every client, decimated like data.
  void set_time(std::uint64_t time_ns);
  /// Sends a `status` message to every client (and keeps it for clients that connect later);
  /// also published on `armada/events` as foxglove.Log stamped with the last set_time().
  void status(status_level level, std::string_view message);

  /// Clients that subscribed to `id` right now (0 for unknown ids).
  [[nodiscard]] std::size_t subscriber_count(channel_id id) const noexcept;
  /// Connected WebSocket clients.
  [[nodiscard]] std::size_t client_count() const noexcept;
  /// Every channel added so far (ids in order; removed channels included, with spec.topic).
  [[nodiscard]] std::vector<std::pair<channel_id, channel_spec>> channels() const;
  /// Counters of every client that ever connected.
  [[nodiscard]] server_stats stats() const;
  [[nodiscard]] const server_config& config() const noexcept;

  struct impl;

private:
  std::unique_ptr<impl> p_;
};

/// The built-in live page (one self-contained HTML document), as served at `/`.
[[nodiscard]] std::string_view live_page_html() noexcept;

/// Topic and schema of the event log channel (status messages as foxglove.Log, JSON).
inline constexpr std::string_view events_topic = "armada/events";
inline constexpr std::string_view events_schema_name = "foxglove.Log";

}  // namespace armada::live
