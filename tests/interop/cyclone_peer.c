/* airs_cyclone_peer: an outside reader and writer of the AIRS topics built on
 * Eclipse Cyclone DDS, from the C types that Cyclone's idlc generates from
 * idl/airs_mec.idl at build time. Nothing of the project's Fast DDS code is
 * linked: it checks the contract (docs/topics.md) against another vendor.
 *
 *   CYCLONEDDS_URI=file://tests/interop/cyclonedds_loopback.xml \
 *     airs_cyclone_peer --domain 7 --steps 60 --out DIR [--actor 0] [--inject 20] [--timeout 60]
 *
 * It reads every airs/step_outcome of actor A (partition actor_A) and writes
 * DIR/steps.csv, the rows env_node writes to metrics/steps_actorA.csv computed
 * from the outcome's fields (the same columns and printf formats; sums and
 * means over the UEs left to right: Eigen's order for K <= 2, the test's K). It reads
 * airs/policy_weights and writes DIR/weights.csv: per sample the policy,
 * version, format, blob size, whether the CRC-32 (zlib's) matches, whether
 * the blob is framed as airs-policy/2 (a safetensors file, docs/topics.md)
 * and its header's length; the newest blob of each policy goes to
 * DIR/<policy>.safetensors.
 * With --inject R, once the first outcome is in and its writers have matched,
 * it publishes R rounds of malformed samples on the topics the nodes read, each
 * a genuine outcome's values with one defect: a wrong contract version, a NaN,
 * a wrong length, on airs/short_action (read by env_node), airs/short_state
 * (the short agent, a training learner) and airs/step_outcome (the learner);
 * DIR/injected.txt counts them by topic and kind. The run id is the first one
 * heard; samples of other runs are counted, not used.
 *
 * Exits 0 once --steps outcomes, at least one weights sample (unless
 * --no-weights) and the injection are done and the reliable writers' samples
 * are acknowledged; 1 on a timeout or an error, naming what was missing. */
#define _POSIX_C_SOURCE 200809L /* clock_gettime */
#include <errno.h>
#include <getopt.h>
#include <inttypes.h>
#include <math.h>
#include <stdbool.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include <zlib.h>

#include "dds/dds.h"
#include "airs_mec.h"

enum { kContract = 0, kNan = 1, kSize = 2, kKinds = 3 };
static const char *const kKindNames[kKinds] = {"contract", "non_finite", "size"};
enum { kAction = 0, kState = 1, kOutcome = 2, kTopics = 3 };
static const char *const kTopicNames[kTopics] = {"airs/short_action", "airs/short_state", "airs/step_outcome"};

typedef struct {
  int domain;
  unsigned actor;
  long steps;
  const char *out_dir;
  int inject_rounds;
  double timeout_s;
  bool need_weights;
} Options;

typedef struct {
  Options o;
  dds_entity_t participant, r_outcome, r_weights, w[kTopics];
  uint64_t run_id;
  long outcomes, other_run, seq_gaps, weights, weights_bad;
  uint64_t last_seq;
  bool have_template, injected;
  airs_msg_StepOutcome tmpl; /* a deep copy of the first outcome */
  unsigned long sent[kTopics][kKinds];
  FILE *steps_csv, *weights_csv;
} Peer;

static void die(const char *what, dds_return_t rc) {
  fprintf(stderr, "airs_cyclone_peer: %s: %s\n", what, rc < 0 ? dds_strretcode(rc) : "failed");
  exit(1);
}

static double now_s(void) {
  struct timespec t;
  clock_gettime(CLOCK_MONOTONIC, &t);
  return (double)t.tv_sec + 1e-9 * (double)t.tv_nsec;
}

/* ---- QoS: those of launch/dds_profiles.xml, on the XCDR1 the Fast DDS nodes speak ---- */

static dds_qos_t *qos_of(bool reliable, bool transient_local, bool keep_all) {
  dds_qos_t *q = dds_create_qos();
  dds_qset_reliability(q, reliable ? DDS_RELIABILITY_RELIABLE : DDS_RELIABILITY_BEST_EFFORT, DDS_SECS(5));
  dds_qset_durability(q, transient_local ? DDS_DURABILITY_TRANSIENT_LOCAL : DDS_DURABILITY_VOLATILE);
  if (keep_all) {
    dds_qset_history(q, DDS_HISTORY_KEEP_ALL, 0);
  } else {
    dds_qset_history(q, DDS_HISTORY_KEEP_LAST, 1);
  }
  const dds_data_representation_id_t xcdr1 = DDS_DATA_REPRESENTATION_XCDR1;
  dds_qset_data_representation(q, 1, &xcdr1);
  return q;
}

static dds_entity_t topic_of(dds_entity_t pp, const dds_topic_descriptor_t *desc, const char *name) {
  const dds_entity_t t = dds_create_topic(pp, desc, name, NULL, NULL);
  if (t < 0) die(name, t);
  return t;
}

/* ---- the metrics row of one outcome (env/metrics.cpp's RunMetrics::step) ---- */

static double sum_of(const dds_sequence_double *s) {
  double a = 0.0;
  for (uint32_t i = 0; i < s->_length; ++i) a += s->_buffer[i];
  return a;
}

static void write_row(FILE *f, const airs_msg_StepOutcome *o) {
  const double k = (double)o->num_ues;
  /* varrho_k = 1 exactly when U_k = varrho_k L_k / E_k > 0 (L_k > 0). */
  double met = 0.0;
  for (uint32_t i = 0; i < o->utility._length; ++i) met += o->utility._buffer[i] > 0.0 ? 1.0 : 0.0;
  fprintf(f, "%d,%d,%d,%d,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,%" PRIu64 "\n", o->header.episode,
          o->header.long_index, o->header.short_index, o->airs_grid_index, o->reward, sum_of(&o->utility),
          sum_of(&o->energy_j), sum_of(&o->sinr) / k, sum_of(&o->rate_bps) / k, sum_of(&o->offload_ratio) / k, met / k,
          o->policy_version);
}

/* ---- airs-policy/2: a safetensors file, framed independently of the project's parser ---- */

/* True if the blob is a safetensors file (u64 little-endian header length N,
 * N bytes of a JSON object, the data after it) whose header names the format
 * airs-policy/2 and the network kind `want_kind`, as the project's writer
 * spells them (compact JSON); the header's length goes to `header_bytes`.
 * interop_test.py parses the header whole (json) from the blob written to
 * DIR/<policy>.safetensors. */
static bool frame_policy(const uint8_t *p, uint32_t n, const char *want_kind, uint64_t *header_bytes) {
  if (n < 8) return false;
  uint64_t len = 0;
  for (int i = 7; i >= 0; --i) len = len << 8 | p[i];
  *header_bytes = len;
  if (len < 2 || len > n - 8 || p[8] != '{') return false;
  uint64_t end = 8 + len;
  while (end > 8 && p[end - 1] == ' ') --end;
  if (p[end - 1] != '}') return false;
  char *header = calloc(len + 1, 1);
  memcpy(header, p + 8, len);
  char kind[64];
  snprintf(kind, sizeof kind, "\"kind\":\"%s\"", want_kind);
  const bool ok = strlen(header) == len && strstr(header, "\"format\":\"airs-policy/2\"") != NULL && strstr(header, kind) != NULL;
  free(header);
  return ok;
}

static void write_blob(const char *dir, const char *policy, const uint8_t *p, uint32_t n) {
  char path[4096];
  snprintf(path, sizeof path, "%s/%s.safetensors", dir, policy);
  FILE *f = fopen(path, "wb");
  if (f == NULL || fwrite(p, 1, n, f) != n || fclose(f) != 0) {
    fprintf(stderr, "airs_cyclone_peer: cannot write %s: %s\n", path, strerror(errno));
    exit(1);
  }
}

static const char *const kPolicyKinds[3] = {"actor", "encoder", "q"};
static const char *const kPolicies[3] = {"short_actor", "short_encoder", "long"};

/* ---- receiving ---- */

static bool our_run(Peer *p, const airs_msg_SampleHeader *h) {
  if (p->run_id == 0) p->run_id = h->run_id;
  if (h->run_id != p->run_id) {
    ++p->other_run;
    return false;
  }
  return true;
}

static dds_sequence_double copy_d(const dds_sequence_double *s, uint32_t extra) {
  dds_sequence_double d = {s->_length + extra, s->_length, calloc(s->_length + extra + 1, sizeof(double)), false};
  if (s->_length > 0) memcpy(d._buffer, s->_buffer, s->_length * sizeof(double));
  return d;
}

static dds_sequence_float copy_f(const dds_sequence_float *s) {
  dds_sequence_float d = {s->_length, s->_length, calloc(s->_length + 1, sizeof(float)), false};
  if (s->_length > 0) memcpy(d._buffer, s->_buffer, s->_length * sizeof(float));
  return d;
}

static void keep_template(Peer *p, const airs_msg_StepOutcome *o) {
  airs_msg_StepOutcome *t = &p->tmpl;
  *t = *o;
  t->workload_bits = copy_d(&o->workload_bits, 0);
  t->h_as = copy_f(&o->h_as);
  t->h_ua = copy_f(&o->h_ua);
  t->prev_rate_bps = copy_d(&o->prev_rate_bps, 0);
  t->offload_ratio = copy_d(&o->offload_ratio, 0);
  t->airs_phase = copy_d(&o->airs_phase, 0);
  t->sinr = copy_d(&o->sinr, 0);
  t->rate_bps = copy_d(&o->rate_bps, 0);
  t->latency_s = copy_d(&o->latency_s, 0);
  t->energy_j = copy_d(&o->energy_j, 0);
  t->utility = copy_d(&o->utility, 0);
  t->r_out = copy_d(&o->r_out, 0);
  p->have_template = true;
}

static void take_outcomes(Peer *p) {
  void *samples[32] = {NULL};
  dds_sample_info_t info[32];
  const dds_return_t n = dds_take(p->r_outcome, samples, info, 32, 32);
  if (n < 0) die("take airs/step_outcome", n);
  for (dds_return_t i = 0; i < n; ++i) {
    if (!info[i].valid_data) continue;
    const airs_msg_StepOutcome *o = samples[i];
    if (o->header.actor_id != p->o.actor || !our_run(p, &o->header)) continue;
    if (o->header.seq != p->last_seq + 1) ++p->seq_gaps;
    p->last_seq = o->header.seq;
    write_row(p->steps_csv, o);
    ++p->outcomes;
    if (!p->have_template) keep_template(p, o);
  }
  if (n > 0) dds_return_loan(p->r_outcome, samples, n);
}

static void take_weights(Peer *p) {
  void *samples[8] = {NULL};
  dds_sample_info_t info[8];
  const dds_return_t n = dds_take(p->r_weights, samples, info, 8, 8);
  if (n < 0) die("take airs/policy_weights", n);
  for (dds_return_t i = 0; i < n; ++i) {
    if (!info[i].valid_data) continue;
    const airs_msg_PolicyWeights *w = samples[i];
    if (!our_run(p, &w->header)) continue;
    const uint32_t crc = (uint32_t)crc32(0L, w->blob._buffer, w->blob._length);
    const bool crc_ok = crc == w->crc32 && w->header.contract_version == airs_msg_AIRS_CONTRACT_VERSION;
    const char *kind = NULL;
    for (int j = 0; j < 3; ++j) {
      if (strcmp(w->policy, kPolicies[j]) == 0) kind = kPolicyKinds[j];
    }
    uint64_t header_bytes = 0;
    const bool decoded = kind != NULL && strcmp(w->format, "airs-policy/2") == 0 &&
                         frame_policy(w->blob._buffer, w->blob._length, kind, &header_bytes);
    if (decoded && crc_ok) write_blob(p->o.out_dir, w->policy, w->blob._buffer, w->blob._length);
    fprintf(p->weights_csv, "%s,%" PRIu64 ",%s,%" PRIu32 ",%d,%d,%" PRIu64 "\n", w->policy, w->version, w->format,
            w->blob._length, crc_ok ? 1 : 0, decoded ? 1 : 0, header_bytes);
    ++p->weights;
    if (!crc_ok || !decoded) ++p->weights_bad;
  }
  if (n > 0) dds_return_loan(p->r_weights, samples, n);
}

/* ---- malformed samples: a genuine outcome's values with one defect each ---- */

static airs_msg_SampleHeader forged_header(const Peer *p, uint64_t seq, int kind) {
  airs_msg_SampleHeader h = p->tmpl.header;
  h.contract_version = kind == kContract ? airs_msg_AIRS_CONTRACT_VERSION + 1 : airs_msg_AIRS_CONTRACT_VERSION;
  h.run_id = p->run_id;
  h.actor_id = p->o.actor;
  h.seq = seq;
  return h;
}

static void write_or_die(dds_entity_t w, const void *sample, const char *topic) {
  const dds_return_t rc = dds_write(w, sample);
  if (rc != DDS_RETCODE_OK) die(topic, rc);
}

static void forge(Peer *p, int kind, uint64_t seq) {
  const airs_msg_StepOutcome *t = &p->tmpl;
  const uint32_t k = t->num_ues;

  airs_msg_ShortAction a = {0};
  a.header = forged_header(p, seq, kind);
  a.state_seq = 0; /* answers no state, whatever else were wrong with it */
  a.offload_ratio = copy_d(&t->offload_ratio, 1);
  a.airs_phase = copy_d(&t->airs_phase, 0);
  if (kind == kNan) a.offload_ratio._buffer[0] = NAN;
  if (kind == kSize) a.offload_ratio._buffer[a.offload_ratio._length++] = 0.5; /* K + 1 ratios */
  write_or_die(p->w[kAction], &a, kTopicNames[kAction]);
  free(a.offload_ratio._buffer);
  free(a.airs_phase._buffer);

  airs_msg_ShortState s = {0};
  s.header = forged_header(p, seq, kind);
  s.num_ues = k;
  s.ap_antennas = t->ap_antennas;
  s.airs_elements = t->airs_elements;
  s.workload_bits = t->workload_bits;
  s.h_as = copy_f(&t->h_as);
  s.h_ua = t->h_ua;
  s.prev_rate_bps = t->prev_rate_bps;
  memcpy(s.airs_position_m, t->airs_position_m, sizeof s.airs_position_m);
  s.airs_grid_index = t->airs_grid_index;
  if (kind == kNan) s.h_as._buffer[0] = NAN;
  if (kind == kSize) --s.h_as._length; /* one float short */
  write_or_die(p->w[kState], &s, kTopicNames[kState]);
  free(s.h_as._buffer);

  airs_msg_StepOutcome o = *t;
  o.header = forged_header(p, seq, kind);
  o.sinr = copy_d(&t->sinr, 1);
  if (kind == kNan) o.reward = NAN;
  if (kind == kSize) o.sinr._buffer[o.sinr._length++] = 1.0; /* K + 1 SINRs */
  write_or_die(p->w[kOutcome], &o, kTopicNames[kOutcome]);
  free(o.sinr._buffer);

  for (int topic = 0; topic < kTopics; ++topic) ++p->sent[topic][kind];
}

static bool writers_matched(const Peer *p) {
  for (int topic = 0; topic < kTopics; ++topic) {
    dds_publication_matched_status_t st;
    if (dds_get_publication_matched_status(p->w[topic], &st) < 0 || st.current_count < 1) return false;
  }
  return true;
}

static void inject(Peer *p) {
  uint64_t seq = 1000000000ull;
  for (int round = 0; round < p->o.inject_rounds; ++round) {
    for (int kind = 0; kind < kKinds; ++kind) forge(p, kind, ++seq);
    dds_sleepfor(DDS_MSECS(2));
  }
  p->injected = true;
}

/* ---- set-up ---- */

static void usage(void) {
  fprintf(stderr,
          "usage: airs_cyclone_peer --domain D --steps N --out DIR [--actor A] [--inject ROUNDS] [--timeout S] "
          "[--no-weights]\n");
  exit(2);
}

static Options parse_options(int argc, char **argv) {
  Options o = {-1, 0, -1, NULL, 0, 60.0, true};
  static const struct option longs[] = {{"domain", required_argument, NULL, 'd'},  {"actor", required_argument, NULL, 'a'},
                                        {"steps", required_argument, NULL, 's'},   {"out", required_argument, NULL, 'o'},
                                        {"inject", required_argument, NULL, 'i'},  {"timeout", required_argument, NULL, 't'},
                                        {"no-weights", no_argument, NULL, 'n'},    {NULL, 0, NULL, 0}};
  for (int c; (c = getopt_long(argc, argv, "", longs, NULL)) != -1;) {
    switch (c) {
      case 'd': o.domain = atoi(optarg); break;
      case 'a': o.actor = (unsigned)strtoul(optarg, NULL, 10); break;
      case 's': o.steps = strtol(optarg, NULL, 10); break;
      case 'o': o.out_dir = optarg; break;
      case 'i': o.inject_rounds = atoi(optarg); break;
      case 't': o.timeout_s = strtod(optarg, NULL); break;
      case 'n': o.need_weights = false; break;
      default: usage();
    }
  }
  if (o.domain < 0 || o.domain > 232 || o.steps < 1 || o.out_dir == NULL || o.inject_rounds < 0 || !(o.timeout_s > 0)) usage();
  return o;
}

static FILE *open_out(const char *dir, const char *name) {
  char path[4096];
  snprintf(path, sizeof path, "%s/%s", dir, name);
  FILE *f = fopen(path, "w");
  if (f == NULL) {
    fprintf(stderr, "airs_cyclone_peer: cannot write %s: %s\n", path, strerror(errno));
    exit(1);
  }
  return f;
}

static void create_entities(Peer *p) {
  p->participant = dds_create_participant((dds_domainid_t)p->o.domain, NULL, NULL);
  if (p->participant < 0) die("create participant (is CYCLONEDDS_URI valid?)", p->participant);
  char partition[32];
  snprintf(partition, sizeof partition, "actor_%u", p->o.actor);
  const char *parts[1] = {partition};
  dds_qos_t *pq = dds_create_qos();
  dds_qset_partition(pq, 1, parts);
  const dds_entity_t data_sub = dds_create_subscriber(p->participant, pq, NULL);
  const dds_entity_t data_pub = dds_create_publisher(p->participant, pq, NULL);
  dds_delete_qos(pq);
  if (data_sub < 0 || data_pub < 0) die("create publisher/subscriber", data_sub < 0 ? data_sub : data_pub);

  const dds_entity_t t_outcome = topic_of(p->participant, &airs_msg_StepOutcome_desc, "airs/step_outcome");
  const dds_entity_t t_weights = topic_of(p->participant, &airs_msg_PolicyWeights_desc, "airs/policy_weights");
  const dds_entity_t t_action = topic_of(p->participant, &airs_msg_ShortAction_desc, "airs/short_action");
  const dds_entity_t t_state = topic_of(p->participant, &airs_msg_ShortState_desc, "airs/short_state");

  /* airs_reliable; not this participant's own forged outcomes. */
  dds_qos_t *rq = qos_of(true, false, true);
  dds_qset_ignorelocal(rq, DDS_IGNORELOCAL_PARTICIPANT);
  p->r_outcome = dds_create_reader(data_sub, t_outcome, rq, NULL);
  dds_delete_qos(rq);
  /* airs_weights (reliable, transient-local), in the default partition; every version. */
  dds_qos_t *wq = qos_of(true, true, true);
  p->r_weights = dds_create_reader(p->participant, t_weights, wq, NULL);
  dds_delete_qos(wq);
  if (p->r_outcome < 0 || p->r_weights < 0) die("create readers", p->r_outcome < 0 ? p->r_outcome : p->r_weights);

  dds_qos_t *xq = qos_of(true, false, true);
  p->w[kAction] = dds_create_writer(data_pub, t_action, xq, NULL);
  p->w[kState] = dds_create_writer(data_pub, t_state, xq, NULL);
  p->w[kOutcome] = dds_create_writer(data_pub, t_outcome, xq, NULL);
  dds_delete_qos(xq);
  for (int topic = 0; topic < kTopics; ++topic) {
    if (p->w[topic] < 0) die(kTopicNames[topic], p->w[topic]);
  }
}

int main(int argc, char **argv) {
  Peer p;
  memset(&p, 0, sizeof p);
  p.o = parse_options(argc, argv);
  p.steps_csv = open_out(p.o.out_dir, "steps.csv");
  p.weights_csv = open_out(p.o.out_dir, "weights.csv");
  fprintf(p.steps_csv,
          "episode,long_index,short_index,airs_grid_index,reward,sum_utility,sum_energy_j,mean_sinr,"
          "mean_rate_bps,mean_offload_ratio,deadline_met,policy_version\n");
  fprintf(p.weights_csv, "policy,version,format,bytes,crc_ok,decoded,header_bytes\n");
  create_entities(&p);

  const dds_entity_t ws = dds_create_waitset(p.participant);
  const dds_entity_t c_outcome = dds_create_readcondition(p.r_outcome, DDS_ANY_STATE);
  const dds_entity_t c_weights = dds_create_readcondition(p.r_weights, DDS_ANY_STATE);
  dds_waitset_attach(ws, c_outcome, 0);
  dds_waitset_attach(ws, c_weights, 0);
  fprintf(stderr, "airs_cyclone_peer: domain %d, actor %u: waiting for %ld outcomes\n", p.o.domain, p.o.actor, p.o.steps);

  const double deadline = now_s() + p.o.timeout_s;
  bool done = false;
  while (!done && now_s() < deadline) {
    dds_waitset_wait(ws, NULL, 0, DDS_MSECS(50));
    take_outcomes(&p);
    take_weights(&p);
    if (!p.injected && p.o.inject_rounds > 0 && p.have_template && writers_matched(&p)) inject(&p);
    done = p.outcomes >= p.o.steps && (p.o.inject_rounds == 0 || p.injected) && (!p.o.need_weights || p.weights > 0);
  }
  /* The forged samples reach every reliable reader before this participant leaves. */
  for (int topic = 0; topic < kTopics; ++topic) dds_wait_for_acks(p.w[topic], DDS_SECS(5));
  fclose(p.steps_csv);
  fclose(p.weights_csv);
  FILE *inj = open_out(p.o.out_dir, "injected.txt");
  for (int topic = 0; topic < kTopics; ++topic) {
    for (int kind = 0; kind < kKinds; ++kind) fprintf(inj, "%s %s %lu\n", kTopicNames[topic], kKindNames[kind], p.sent[topic][kind]);
  }
  fclose(inj);
  printf("run_id %" PRIu64 "\noutcomes %ld\nseq_gaps %ld\nother_run %ld\nweights %ld\nweights_bad %ld\n", p.run_id,
         p.outcomes, p.seq_gaps, p.other_run, p.weights, p.weights_bad);
  dds_delete(p.participant);
  if (!done) {
    fprintf(stderr, "airs_cyclone_peer: timed out after %.0f s: %ld of %ld outcomes, %ld weights samples, %s\n",
            p.o.timeout_s, p.outcomes, p.o.steps, p.weights,
            p.o.inject_rounds == 0 ? "no injection asked" : p.injected ? "injected" : "nothing injected");
    return 1;
  }
  return 0;
}
