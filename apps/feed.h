// `roomex feed`: the reference driver. Streams a recorded sequence (io/sequence.h) to
// `roomex serve` as a robot's driver would, prints every decision, reconnects when the
// connection drops (or the server is restarted) and resends only what the server lacks.
#pragma once

#include <iosfwd>
#include <string>
#include <vector>

#include "io/net/frame.h"
#include "io/net/messages.h"
#include "io/formats/sequence.h"
#include "io/net/socket.h"

namespace roomex::app {

struct FeedOptions {
  std::string dir;                      // the recorded sequence
  io::Endpoint to;                      // the server
  io::SequenceOptions sequence;         // pose source and file
  double rate_hz = 0.0;                 // scans per second at most (0: as the server answers)
  int window = 2;                       // scans sent but not yet answered, at most
  double connect_timeout_s = 10.0;      // s; how long each (re)connection keeps trying
  double idle_timeout_s = 30.0;         // s; a server silent this long is taken as gone
  double heartbeat_interval_s = 1.0;    // s; a heartbeat after this long without sending
  double finish_timeout_s = 600.0;      // s; wait for the server's bye after ours
  int max_reconnects = 10;              // connections lost before giving up
  uint32_t max_message_bytes = io::kDefaultMaxPayloadBytes;  // bytes; larger frames refused
  bool say_bye = true;                  // end with bye: the server finishes the session
  std::string token_file;               // the server's shared secret ("" = none)
  bool quiet = false;                   // no line per decision
  void Validate() const;                // throws std::invalid_argument naming the field
};

struct FeedResult {
  int scans = 0;               // in the sequence
  int accepted = 0;            // acknowledged as journaled
  int refused = 0;             // acknowledged as refused (see refusals)
  int answered = 0;            // decisions received for the sequence's scans
  int already_in_session = 0;  // the server had them from its journal (a restart)
  int after_done = 0;          // after the exploration_done decision: not sent (or
                               // refused for it), as a driver stops there
  int reconnects = 0;          // connections lost and made again
  bool finished = false;       // the server answered our bye with its own (else `error`)
  std::vector<io::DecisionMessage> decisions;  // in the order received
  std::vector<io::AckMessage> refusals;
  std::string error;           // why the feed gave up, empty when it did not
  // Every scan up to exploration done acknowledged and answered (or already in the
  // session), none refused.
  bool ok() const {
    return error.empty() && refused == 0 && answered + already_in_session + after_done == scans;
  }
};

// Streams the sequence in `options.dir` to the server. Throws what SequenceReader throws
// for a bad folder; a connection that cannot be made within the timeouts, or lost more
// than max_reconnects times, ends the feed with `error` set.
FeedResult RunFeed(const FeedOptions& options, std::ostream& out);

// `roomex feed DIR --to HOST:PORT ...` (argv[1] == "feed"); returns the exit code.
int FeedMain(int argc, char** argv);

}  // namespace roomex::app
