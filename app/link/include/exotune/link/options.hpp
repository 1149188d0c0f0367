// How a link endpoint joins DDS: domain, security files, lease times (app/link/README.md).
//
// Both sides (LinkServer on the device, LinkClient on the console) take a LinkOptions.
// Construction of either throws std::runtime_error with the reason when DDS refuses
// (STACK.md: a security mistake is a plain -1 from dds_create_participant; the library
// checks the files first so the message names the one that is missing).
#pragma once

#include <chrono>
#include <cstdint>
#include <optional>
#include <string>

namespace exotune::link {

// The six DDS Security inputs of one identity (paths; "file:" is added by the library).
struct SecurityFiles {
  std::string identity_ca;           // the clinic CA certificate (PEM)
  std::string identity_certificate;  // this participant's certificate, signed by the CA
  std::string private_key;           // its private key (PEM, unencrypted)
  std::string permissions_ca;        // CA that signed governance and permissions
  std::string governance;            // signed governance document (S/MIME, .p7s)
  std::string permissions;           // signed permissions of this identity (.p7s)

  // The layout written by app/link/make-dev-pki.sh: DIR/ca.pem, DIR/governance.p7s,
  // DIR/<identity>.cert.pem, DIR/<identity>.key.pem, DIR/<identity>.permissions.p7s.
  static SecurityFiles FromPkiDir(const std::string& dir, const std::string& identity);
};

struct LinkOptions {
  // DDS domain (0-230). Tests give every case its own (STACK.md: ctest -j).
  std::uint32_t domain_id = 0;
  // nullopt: DDS Security off. Only tests of the unauthenticated case use that; the
  // governance refuses unauthenticated participants, so such a link sees nothing.
  std::optional<SecurityFiles> security;
  // Participant lease announced to peers (Cyclone Discovery/LeaseDuration). A peer
  // killed with -9 or cut off is declared gone after about this long.
  std::chrono::milliseconds participant_lease{1000};
  // Automatic liveliness lease of every writer: what each side watches to notice the
  // other's loss within 1 s (STACK.md: 1 s lease noticed after 0.4-0.6 s).
  std::chrono::milliseconds liveliness_lease{800};
  // Telemetry reliability. Reliable is the default (lost samples are repaired; both were
  // lossless on loopback, README "Measured"); best-effort exists so the bench can compare.
  bool telemetry_reliable = true;
  // Extra Cyclone XML inserted inside <Domain> (e.g. <General><Interfaces>...), or "".
  std::string extra_domain_xml;
  // Cyclone's receive thread (one: MultipleReceiveThreads off, the configuration cannot
  // name "recvUC") and its timed-event thread "tev" at SCHED_FIFO this priority, when
  // the process may (CAP_SYS_NICE, rtprio; else they stay normal threads). nullopt: the
  // role's default, 50 for LinkServer (below the daemon's loop at 80, beside its bridge)
  // and normal threads for LinkClient; 0: normal threads. Under load a normal receive
  // thread holding the telemetry writer's lock (acknowledgements) made dds_write wait
  // ~3 ms, and the console's made delivery wait (app/link/README.md "Measured"). The
  // first participant of a domain in the process decides.
  std::optional<int> dds_thread_fifo_priority;
};

}  // namespace exotune::link
