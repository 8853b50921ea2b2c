// Bytes on the wire per task and per result (issue 16, goal 6): every genome of a real population
// encoded as the server leases it (the real task codec: packed genome, the project's complete evaluation
// settings, ids and seeds), and evaluated once for a real result, then the protobuf sizes of a
// LeaseResponse and a SubmitResultsRequest with one and with eight of them. From those, what a
// pool of --cores cores, each evaluation taking --task-ms, costs the server's network.
//
//   wire_bench --from FINAL_POPULATION.json [--spec SPEC] [--cores 10000] [--task-ms 20]
//
// gRPC adds to each message a 5-byte length prefix and HTTP/2 a 9-byte DATA frame header; each
// call also has HEADERS frames (HPACK-compressed after a connection's first call), not counted.
// Then the batches of tasks deflated as gRPC's message compression would (zlib, levels 1 and 6,
// as its "gzip"; not enabled in ERO), with the CPU time of compressing and inflating them.
#include <google/protobuf/wire_format_lite.h>
#include <zlib.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <numeric>
#include <string>
#include <vector>

#include "bench/population_file.h"
#include "bench/spec_file.h"
#include "common/evaluation/evaluation_result.h"
#include "common/genome/genome_packed.h"
#include "common/genome/genome_proto.h"
#include "common/rpc/task_codec.h"
#include "common/spec/spec_text.h"
#include "ero/v1/service.pb.h"
#include "server/project/project_spec.h"
#include "worker/sim/evaluation.h"

namespace {

struct Stats {
  double mean = 0, median = 0, max = 0;
};

Stats Of(std::vector<double> v) {
  Stats s;
  if (v.empty()) return s;
  std::sort(v.begin(), v.end());
  s.mean = std::accumulate(v.begin(), v.end(), 0.0) / static_cast<double>(v.size());
  s.median = v[v.size() / 2];
  s.max = v.back();
  return s;
}

void Row(const char* what, const Stats& s) {
  std::printf("| %-48s | %8.0f | %8.0f | %8.0f |\n", what, s.mean, s.median, s.max);
}

// The sizes of every genome's task, result and the messages carrying them.
struct Sizes {
  std::vector<double> task, genome, message_genome, settings, lease1, lease8, result, submit1, submit8, nodes,
      neurons;
  std::vector<std::string> leases8, leases32;  // serialized LeaseResponses of 8 and 32 tasks
};

// A batch deflated at `level`: bytes per task, and microseconds per task to compress and to
// inflate (the best of five runs over every batch).
struct Deflated {
  double bytes = 0, compress_us = 0, inflate_us = 0;
};

Deflated Deflate(const std::vector<std::string>& batches, int tasks_per_batch, int level) {
  using Clock = std::chrono::steady_clock;
  Deflated d;
  d.compress_us = d.inflate_us = 1e300;
  double tasks = 0, bytes = 0;
  for (int run = 0; run < 5; ++run) {
    double compress = 0, inflate = 0;
    tasks = bytes = 0;
    for (const std::string& batch : batches) {
      uLongf size = compressBound(batch.size());
      std::string out(size, '\0');
      auto start = Clock::now();
      compress2(reinterpret_cast<Bytef*>(out.data()), &size,
                reinterpret_cast<const Bytef*>(batch.data()), batch.size(), level);
      compress += std::chrono::duration<double, std::micro>(Clock::now() - start).count();
      std::string back(batch.size(), '\0');
      uLongf back_size = back.size();
      start = Clock::now();
      uncompress(reinterpret_cast<Bytef*>(back.data()), &back_size,
                 reinterpret_cast<const Bytef*>(out.data()), size);
      inflate += std::chrono::duration<double, std::micro>(Clock::now() - start).count();
      if (back_size != batch.size() || back != batch) std::exit(2);  // (never: zlib round trip)
      bytes += static_cast<double>(size);
      tasks += tasks_per_batch;
    }
    d.compress_us = std::min(d.compress_us, compress / tasks);
    d.inflate_us = std::min(d.inflate_us, inflate / tasks);
  }
  d.bytes = bytes / tasks;
  return d;
}

Sizes Measure(const std::vector<ero::Genome>& genomes, const ero::EvaluationOptions& options,
              std::uint64_t project_seed) {
  Sizes z;
  ero::v1::LeaseResponse batch, batch32;
  ero::v1::SubmitResultsRequest results;
  results.set_worker_id(123456789012);
  for (std::size_t i = 0; i < genomes.size(); ++i) {
    const ero::EvaluationSeed seed(project_seed, i + 1);
    const ero::v1::Task t =
        ero::EncodeTask(1000000 + i, 1, 150, static_cast<int>(i), 0, genomes[i], options, seed);
    z.task.push_back(static_cast<double>(t.ByteSizeLong()));
    // (A field's bytes: its tag, its length, its contents.)
    const auto field = [](std::size_t n) {
      return static_cast<double>(1 + google::protobuf::internal::WireFormatLite::LengthDelimitedSize(n));
    };
    z.genome.push_back(field(t.packed_genome().size()));
    z.message_genome.push_back(field(ero::ToProto(genomes[i]).ByteSizeLong()));
    z.settings.push_back(static_cast<double>(t.evaluation().ByteSizeLong()));
    z.nodes.push_back(static_cast<double>(genomes[i].nodes.size()));
    std::size_t n = genomes[i].brain.neurons.size();
    for (const auto& node : genomes[i].nodes) n += node.network.neurons.size();
    z.neurons.push_back(static_cast<double>(n));
    ero::v1::LeaseResponse one;
    *one.add_tasks() = t;
    z.lease1.push_back(static_cast<double>(one.ByteSizeLong()));
    *batch.add_tasks() = t;
    *batch32.add_tasks() = t;
    if (batch32.tasks_size() == 32) {
      z.leases32.push_back(batch32.SerializeAsString());
      batch32.Clear();
    }

    ero::v1::TaskResult r;
    r.set_task_id(t.task_id());
    *r.mutable_result() = ero::ToProto(ero::Evaluate(genomes[i], options, seed));
    r.set_wall_seconds(0.0213);
    z.result.push_back(static_cast<double>(r.ByteSizeLong()));
    ero::v1::SubmitResultsRequest single;
    single.set_worker_id(123456789012);
    *single.add_results() = r;
    z.submit1.push_back(static_cast<double>(single.ByteSizeLong()));
    *results.add_results() = r;
    if (batch.tasks_size() == 8) {
      z.lease8.push_back(static_cast<double>(batch.ByteSizeLong()) / 8.0);
      z.leases8.push_back(batch.SerializeAsString());
      z.submit8.push_back(static_cast<double>(results.ByteSizeLong()) / 8.0);
      batch.Clear();
      results.clear_results();
    }
  }
  return z;
}

// The table of message sizes.
void PrintSizes(const Sizes& z) {
  std::printf("| %-48s | %8s | %8s | %8s |\n", "bytes (protobuf)", "mean", "median", "max");
  std::printf("|%s|---:|---:|---:|\n", std::string(50, '-').c_str());
  Row("task", Of(z.task));
  Row("  of which the genome (packed)", Of(z.genome));
  Row("  the genome as a message (protocol 1)", Of(z.message_genome));
  Row("  of which the evaluation settings", Of(z.settings));
  Row("LeaseResponse with 1 task", Of(z.lease1));
  Row("LeaseResponse with 8 tasks, per task", Of(z.lease8));
  Row("result (TaskResult)", Of(z.result));
  Row("SubmitResultsRequest with 1 result", Of(z.submit1));
  Row("SubmitResultsRequest with 8 results, per result", Of(z.submit8));
}

// Microseconds per genome to write it into a task and serialize it, as a message (protocol 1)
// and packed (now), and to read it back and check it on a worker; the better of 5 passes over
// the population. Printed as a table.
void PrintCodec(const std::vector<ero::Genome>& genomes) {
  using Clock = std::chrono::steady_clock;
  const ero::GenomeLimits limits = ero::WireLimits();
  double best[2][2] = {{1e300, 1e300}, {1e300, 1e300}};  // [packed][decode]
  std::size_t nodes = 0;
  for (int pass = 0; pass < 5; ++pass) {
    for (int packed = 0; packed < 2; ++packed) {
      std::vector<std::string> tasks;
      auto start = Clock::now();
      for (const ero::Genome& g : genomes) {
        ero::v1::Task t;
        packed ? ero::PackGenome(g, *t.mutable_packed_genome())
               : ero::ToProto(g, *t.mutable_genome());
        tasks.push_back(t.SerializeAsString());
      }
      const auto encoded = Clock::now();
      for (const std::string& bytes : tasks) {
        ero::v1::Task t;
        t.ParseFromString(bytes);
        const auto g = packed ? ero::UnpackGenome(t.packed_genome(), limits)
                              : ero::FromProto(t.genome(), limits);
        nodes += g.ok() ? g->nodes.size() : 0;
      }
      const double n = static_cast<double>(genomes.size());
      const std::chrono::duration<double, std::micro> encode = encoded - start;
      const std::chrono::duration<double, std::micro> decode = Clock::now() - encoded;
      best[packed][0] = std::min(best[packed][0], encode.count() / n);
      best[packed][1] = std::min(best[packed][1], decode.count() / n);
    }
  }
  if (nodes == 0) std::exit(3);  // (never: every genome has a node)
  std::printf("\nA genome into a task and serialized (server), parsed and checked (worker), per genome:\n");
  std::printf("| %-26s | %10s | %10s |\n", "genome", "encode", "decode");
  std::printf("|%s|---:|---:|\n", std::string(28, '-').c_str());
  std::printf("| %-26s | %7.2f us | %7.2f us |\n", "as a message (protocol 1)", best[0][0],
              best[0][1]);
  std::printf("| %-26s | %7.2f us | %7.2f us |\n", "packed (now)", best[1][0], best[1][1]);
}

}  // namespace

int main(int argc, char** argv) {
  std::string from;
  std::string spec_path = "examples/swimming.txtpb";
  double cores = 10000;
  double task_ms = 20;
  for (int i = 1; i + 1 < argc; i += 2) {
    const std::string flag = argv[i];
    if (flag == "--from") from = argv[i + 1];
    if (flag == "--spec") spec_path = argv[i + 1];
    if (flag == "--cores") cores = std::atof(argv[i + 1]);
    if (flag == "--task-ms") task_ms = std::atof(argv[i + 1]);
  }
  const std::vector<ero::Genome> genomes = ero::bench::LoadPopulationGenomes(from);
  if (genomes.empty() || cores <= 0 || task_ms <= 0) {
    std::fprintf(stderr, "usage: wire_bench --from FINAL_POPULATION.json [--spec SPEC] "
                         "[--cores 10000] [--task-ms 20]\n");
    return 1;
  }
  const auto project = ero::bench::LoadProject(spec_path);
  if (!project.ok()) {
    std::fprintf(stderr, "%s\n", project.status().ToString().c_str());
    return 1;
  }
  const ero::EvaluationOptions& options = project->evaluation.For(0);

  const Sizes z = Measure(genomes, options, project->seed);
  std::printf(
      "%zu genomes of %s (nodes: mean %.1f, max %.0f; neurons: mean %.1f, max %.0f), "
      "evaluated with %s\n\n",
      genomes.size(), from.c_str(), Of(z.nodes).mean, Of(z.nodes).max, Of(z.neurons).mean,
      Of(z.neurons).max, spec_path.c_str());
  PrintSizes(z);
  PrintCodec(genomes);

  const double rate = cores / (task_ms / 1000.0);
  const double framing = 5 + 9;  // gRPC length prefix + HTTP/2 DATA frame header, per message
  const double out = rate * (Of(z.lease1).mean + framing);
  const double in = rate * (Of(z.submit1).mean + framing);
  const double out8 = rate * (Of(z.lease8).mean + framing / 8);
  const double in8 = rate * (Of(z.submit8).mean + framing / 8);
  std::printf("\n%.0f cores at %.0f ms per evaluation: %.0f tasks/s\n", cores, task_ms, rate);
  std::printf("| %-26s | %14s | %14s |\n", "server network", "out (tasks)", "in (results)");
  std::printf("|%s|---:|---:|\n", std::string(28, '-').c_str());
  std::printf("| %-26s | %9.1f MB/s | %9.1f MB/s |\n", "one task per call", out / 1e6, in / 1e6);
  std::printf("| %-26s | %9.1f MB/s | %9.1f MB/s |\n", "batches of 8", out8 / 1e6, in8 / 1e6);
  std::printf("| %-26s | %9.2f Gb/s | %9.2f Gb/s |\n", "one task per call (bits)", out * 8 / 1e9,
              in * 8 / 1e9);

  std::printf("\nLeaseResponses deflated (zlib, as gRPC's gzip message compression):\n");
  std::printf("| %-32s | %14s | %8s | %18s | %17s | %12s |\n", "batch", "bytes per task",
              "of plain", "compress, per task", "inflate, per task", "server out");
  std::printf("|%s|---:|---:|---:|---:|---:|\n", std::string(34, '-').c_str());
  const struct {
    const char* name;
    const std::vector<std::string>* batches;
    int tasks;
    int level;
  } kinds[] = {{"8 tasks, level 1", &z.leases8, 8, 1},
               {"8 tasks, level 6 (zlib default)", &z.leases8, 8, 6},
               {"32 tasks, level 1", &z.leases32, 32, 1},
               {"32 tasks, level 6 (zlib default)", &z.leases32, 32, 6}};
  for (const auto& k : kinds) {
    if (k.batches->empty()) continue;
    const Deflated d = Deflate(*k.batches, k.tasks, k.level);
    std::printf("| %-32s | %14.0f | %7.0f%% | %15.1f us | %14.1f us | %7.1f MB/s |\n", k.name,
                d.bytes, 100.0 * d.bytes / Of(z.lease8).mean, d.compress_us, d.inflate_us,
                rate * (d.bytes + framing / k.tasks) / 1e6);
  }
  return 0;
}
