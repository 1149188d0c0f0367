// Small RAII wrappers over the Cyclone DDS C API, and the QoS of every topic.
// Private to exotune_link: nothing outside app/link sees a DDS type.
#pragma once

#include <dds/dds.h>

#include <stdexcept>
#include <string>
#include <utility>

#include "exotune/link/options.hpp"

namespace exotune::link::detail {

// Throws std::runtime_error("what: dds error text") when rc < 0.
dds_return_t Check(dds_return_t rc, const std::string& what);

// Owns one DDS entity; dds_delete on destruction (children go with it).
class Entity {
 public:
  Entity() = default;
  explicit Entity(dds_entity_t e) : e_(e) {}
  ~Entity() { Reset(); }
  Entity(Entity&& o) noexcept : e_(std::exchange(o.e_, 0)) {}
  Entity& operator=(Entity&& o) noexcept {
    if (this != &o) {
      Reset();
      e_ = std::exchange(o.e_, 0);
    }
    return *this;
  }
  Entity(const Entity&) = delete;
  Entity& operator=(const Entity&) = delete;
  dds_entity_t get() const { return e_; }
  explicit operator bool() const { return e_ > 0; }
  void Reset() {
    if (e_ > 0) dds_delete(e_);
    e_ = 0;
  }

 private:
  dds_entity_t e_ = 0;
};

// Owns a dds_qos_t.
class Qos {
 public:
  Qos() : q_(dds_create_qos()) {}
  ~Qos() { dds_delete_qos(q_); }
  Qos(const Qos&) = delete;
  Qos& operator=(const Qos&) = delete;
  dds_qos_t* get() const { return q_; }

 private:
  dds_qos_t* q_;
};

// The domain with the link's Cyclone configuration (lease), shared by every link object
// of the process on that domain id (reference counted).
class DomainRef {
 public:
  DomainRef(std::uint32_t domain_id, const LinkOptions& opts);
  ~DomainRef();
  DomainRef(const DomainRef&) = delete;
  DomainRef& operator=(const DomainRef&) = delete;

 private:
  std::uint32_t id_;
};

// A participant on the domain, secured per opts.security (QoS properties).
Entity CreateParticipant(const LinkOptions& opts, const char* role);

// Topic roles and their QoS (README "QoS per topic").
enum class TopicRole { kTelemetry, kStatus, kParams, kCommand, kAck };
const char* TopicName(TopicRole r);
const dds_topic_descriptor_t* TopicDescriptor(TopicRole r);
void ApplyWriterQos(TopicRole r, const LinkOptions& opts, dds_qos_t* q);
void ApplyReaderQos(TopicRole r, const LinkOptions& opts, dds_qos_t* q);

// Topic + writer / reader creation with those QoS. Throws with the DDS reason
// (-13: not allowed by the permissions of this identity).
Entity CreateTopic(dds_entity_t participant, TopicRole r);
Entity CreateWriter(dds_entity_t participant, dds_entity_t topic, TopicRole r,
                    const LinkOptions& opts);
Entity CreateReader(dds_entity_t participant, dds_entity_t topic, TopicRole r,
                    const LinkOptions& opts, const dds_listener_t* listener = nullptr);

// Copies s into a fixed char array of a generated type, truncating, NUL-terminated.
template <std::size_t N>
void CopyString(char (&dst)[N], std::string_view s) {
  const std::size_t n = s.size() < N - 1 ? s.size() : N - 1;
  for (std::size_t i = 0; i < n; ++i) dst[i] = s[i];
  dst[n] = '\0';
}

// CLOCK_MONOTONIC in microseconds (the clock of t_sample_us and t_sent_us).
std::uint64_t MonotonicUs();

}  // namespace exotune::link::detail
