#!/usr/bin/env python3
"""What can be checked here of docker/ and deploy/kubernetes/ without a container engine or a
cluster (docs/deploy.md says what was not run):

* docker/Dockerfile: each runtime image installs exactly the packages that hold the shared
  libraries its binary loads (docker/runtime-packages.sh: ldd, then dpkg -S), runs as a non-root
  user, and starts its binary with flags the binary has;
* docker/compose.yaml: `docker-compose config` accepts it; workers can scale (no fixed name or
  host port); the server's data dir is a volume, tokens come from secrets the services mount;
* deploy/kubernetes/: every manifest parses; the server is a StatefulSet with a persistent
  volume at its --data-dir and a Service, probes go to the gRPC health port, workers are a
  Deployment whose threads are the pod's CPU limit, tokens and TLS come from Secrets the
  kustomization makes, and every path a flag names is mounted.

    deploy_test.py ERO ERO_SERVER ERO_WORKER [unittest arguments...]
"""
import os
import re
import shlex
import subprocess
import sys
import unittest

import yaml

SOURCE = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
BINARIES = {}  # "ero", "ero-server", "ero-worker" -> path


def flags_of(binary):
    """The flags `BINARY --help` lists (the client: also those of its subcommands')."""
    text = subprocess.run([BINARIES[binary], "--help"], capture_output=True, text=True,
                          check=True).stdout
    return set(re.findall(r"(--[a-z][a-z0-9-]*)", text))


def flag_value(args, flag):
    """The value of --flag=VALUE or --flag VALUE in an argument list, or None."""
    for i, arg in enumerate(args):
        if arg.startswith(flag + "="):
            return arg.split("=", 1)[1]
        if arg == flag and i + 1 < len(args):
            return args[i + 1]
    return None


def flags_in(args):
    return {a.split("=", 1)[0] for a in args if a.startswith("--")}


def port_of(address):
    return int(address.rsplit(":", 1)[1])


class DockerfileTest(unittest.TestCase):
    def setUp(self):
        with open(os.path.join(SOURCE, "docker", "Dockerfile")) as f:
            text = f.read().replace("\\\n", " ")  # continuation lines joined
        self.stages = {}
        for stage in re.split(r"^FROM ", text, flags=re.M)[1:]:
            first, _, body = stage.partition("\n")
            name = first.split(" AS ")[1].strip() if " AS " in first else first.strip()
            self.stages[name] = body

    def test_each_runtime_image_installs_exactly_the_packages_of_its_binarys_libraries(self):
        for target, binary in [("ero-server", "ero-server"), ("ero-worker", "ero-worker"),
                               ("ero", "ero")]:
            with self.subTest(target=target):
                self.assertIn(target, self.stages)
                body = self.stages[target]
                libraries = re.search(r'ARG LIBRARIES="([^"]*)"', body)
                self.assertIsNotNone(libraries, f"{target}: no ARG LIBRARIES")
                listed = sorted(libraries.group(1).split())
                needed = subprocess.run(
                    [os.path.join(SOURCE, "docker", "runtime-packages.sh"), BINARIES[binary]],
                    capture_output=True, text=True, check=True).stdout.split()
                self.assertEqual(listed, sorted(needed),
                                 f"{target}: the Dockerfile's LIBRARIES differ from what "
                                 f"docker/runtime-packages.sh {binary} says")
                self.assertRegex(body, r"apt-get install [^\n]*\$\{LIBRARIES\}")
                self.assertRegex(body, r"\nUSER ero\n", f"{target} must not run as root")
                self.assertIn(f"/usr/local/bin/{binary}", body)
                self.assertRegex(body, rf'ENTRYPOINT \["{binary}"')
        self.assertRegex(self.stages["runtime"], r"useradd --system --uid 10001")

    def test_the_servers_default_command_uses_only_its_flags(self):
        command = re.search(r"CMD \[(.*?)\]", self.stages["ero-server"], re.S).group(1)
        args = [a.strip().strip('"') for a in command.split(",")]
        self.assertLessEqual(flags_in(args), flags_of("ero-server"))
        self.assertEqual(flag_value(args, "--data-dir"), "/var/lib/ero/data")
        self.assertIn("VOLUME /var/lib/ero/data", self.stages["ero-server"])

    def test_the_build_context_leaves_out_builds_results_and_secrets(self):
        with open(os.path.join(SOURCE, ".dockerignore")) as f:
            ignored = f.read().split()
        for path in ["build", "results", ".git", "**/secrets"]:
            self.assertIn(path, ignored)


class ComposeTest(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        done = subprocess.run(["docker-compose", "-f", os.path.join(SOURCE, "docker", "compose.yaml"),
                               "config"], capture_output=True, text=True)
        if done.returncode != 0:
            raise AssertionError(f"docker-compose config failed:\n{done.stderr}")
        cls.config = yaml.safe_load(done.stdout)

    def test_workers_scale_and_reach_the_server_by_its_service_name(self):
        services = self.config["services"]
        self.assertEqual(set(services), {"server", "worker", "client"})
        worker = services["worker"]
        # --scale worker=N needs neither a fixed container name nor a host port.
        self.assertNotIn("container_name", worker)
        self.assertNotIn("ports", worker)
        self.assertEqual(worker["environment"]["ERO_SERVER"],
                         f"server:{port_of(flag_value(services['server']['command'], '--listen'))}")
        self.assertLessEqual(flags_in(worker["command"]), flags_of("ero-worker"))
        grace = float(flag_value(worker["command"], "--stop-grace"))
        self.assertLess(grace, float(worker["stop_grace_period"].rstrip("s")))
        self.assertEqual(services["client"]["profiles"], ["client"])

    def test_the_server_keeps_its_data_on_a_volume_and_takes_tokens_from_secrets(self):
        services = self.config["services"]
        server = services["server"]
        self.assertLessEqual(flags_in(server["command"]), flags_of("ero-server"))
        data_dir = flag_value(server["command"], "--data-dir")
        self.assertTrue(any(v.split(":")[1] == data_dir and v.split(":")[0] in self.config["volumes"]
                            for v in server["volumes"]), server["volumes"])
        for service, flags in [("server", ["--client-token-file", "--worker-token-file"]),
                               ("worker", ["--token-file"])]:
            args = services[service]["command"]
            mounted = {s["source"] for s in services[service]["secrets"]}
            for flag in flags:
                path = flag_value(args, flag)
                self.assertTrue(path.startswith("/run/secrets/"), path)
                self.assertIn(os.path.basename(path), mounted)
                self.assertIn(os.path.basename(path), self.config["secrets"])
        # The worker never sees the client's token.
        self.assertEqual({s["source"] for s in services["worker"]["secrets"]}, {"worker_token"})


def load_kubernetes():
    folder = os.path.join(SOURCE, "deploy", "kubernetes")
    with open(os.path.join(folder, "kustomization.yaml")) as f:
        kustomization = yaml.safe_load(f)
    objects = []
    for resource in kustomization["resources"]:
        with open(os.path.join(folder, resource)) as f:
            objects += [d for d in yaml.safe_load_all(f) if d]
    return kustomization, objects


class KubernetesTest(unittest.TestCase):
    def setUp(self):
        self.kustomization, objects = load_kubernetes()
        self.by_kind = {}
        for o in objects:
            self.assertIn("apiVersion", o)
            self.assertIn("name", o["metadata"])
            self.by_kind.setdefault(o["kind"], []).append(o)
        self.secrets = {g["name"]: {os.path.basename(f) for f in g["files"]}
                        for g in self.kustomization["secretGenerator"]}

    def mounted_paths(self, pod, container):
        """Every file path a container sees from a Secret volume -> (secret, key)."""
        volumes = {v["name"]: v for v in pod["volumes"]}
        paths = {}
        for mount in container.get("volumeMounts", []):
            volume = volumes.get(mount["name"])
            if not volume or "secret" not in volume:
                continue
            secret = volume["secret"]["secretName"]
            self.assertIn(secret, self.secrets, f"secret {secret} is not made by the kustomization")
            items = volume["secret"].get("items") or [{"key": k, "path": k}
                                                       for k in self.secrets[secret]]
            for item in items:
                self.assertIn(item["key"], self.secrets[secret])
                paths[os.path.join(mount["mountPath"], item["path"])] = (secret, item["key"])
        return paths

    def test_the_server_is_a_statefulset_with_a_persistent_volume_and_a_service(self):
        (server,) = self.by_kind["StatefulSet"]
        (service,) = self.by_kind["Service"]
        spec = server["spec"]
        self.assertEqual(spec["replicas"], 1)
        self.assertEqual(spec["serviceName"], service["metadata"]["name"])
        self.assertEqual(service["spec"]["selector"], spec["selector"]["matchLabels"])
        self.assertEqual(spec["template"]["metadata"]["labels"], spec["selector"]["matchLabels"])
        pod = spec["template"]["spec"]
        (container,) = pod["containers"]
        args = container["args"]
        self.assertLessEqual(flags_in(args), flags_of("ero-server"))
        # The data dir on the claim's volume.
        claims = {c["metadata"]["name"] for c in spec["volumeClaimTemplates"]}
        data_dir = flag_value(args, "--data-dir")
        self.assertIn(data_dir, {m["mountPath"] for m in container["volumeMounts"]
                                 if m["name"] in claims})
        self.assertEqual(pod["securityContext"]["fsGroup"], pod["securityContext"]["runAsUser"])
        self.assertTrue(pod["securityContext"]["runAsNonRoot"])
        # Service ports -> named container ports -> the flags' ports.
        ports = {p["name"]: p["containerPort"] for p in container["ports"]}
        for p in service["spec"]["ports"]:
            self.assertEqual(ports[p["targetPort"]], p["port"])
        self.assertEqual(ports["grpc"], port_of(flag_value(args, "--listen")))
        self.assertEqual(ports["health"], port_of(flag_value(args, "--health-listen")))
        self.assertEqual(ports["metrics"], port_of(flag_value(args, "--metrics")))
        # Liveness, readiness and startup through the gRPC health service's port.
        for probe in ["livenessProbe", "readinessProbe", "startupProbe"]:
            self.assertEqual(container[probe]["grpc"]["port"], ports["health"], probe)
        self.assertGreater(pod["terminationGracePeriodSeconds"],
                           float(flag_value(args, "--drain-seconds")))
        # TLS and tokens: every file a flag names comes from a Secret.
        files = self.mounted_paths(pod, container)
        for flag in ["--tls-cert", "--tls-key", "--client-token-file", "--worker-token-file"]:
            self.assertIn(flag_value(args, flag), files, flag)

    def test_workers_are_a_deployment_with_threads_from_the_cpu_limit(self):
        (workers,) = self.by_kind["Deployment"]
        (service,) = self.by_kind["Service"]
        pod = workers["spec"]["template"]["spec"]
        (container,) = pod["containers"]
        args = container["args"]
        self.assertLessEqual(flags_in(args), flags_of("ero-worker"))
        env = {e["name"]: e for e in container["env"]}
        self.assertEqual(env["ERO_THREADS"]["valueFrom"]["resourceFieldRef"]["resource"],
                         "limits.cpu")
        self.assertEqual(str(env["ERO_THREADS"]["valueFrom"]["resourceFieldRef"]["divisor"]), "1")
        self.assertEqual(flag_value(args, "--threads"), "$(ERO_THREADS)")
        self.assertIn("cpu", container["resources"]["limits"])
        grpc_port = next(p["port"] for p in service["spec"]["ports"] if p["name"] == "grpc")
        self.assertEqual(env["ERO_SERVER"]["value"], f"{service['metadata']['name']}:{grpc_port}")
        files = self.mounted_paths(pod, container)
        self.assertEqual(files[flag_value(args, "--token-file")], ("ero-tokens", "worker.token"))
        self.assertEqual(files[flag_value(args, "--tls-ca")], ("ero-tls", "ca.crt"))
        # Only the worker token and the CA reach a worker's pod.
        self.assertEqual(set(files.values()), {("ero-tokens", "worker.token"), ("ero-tls", "ca.crt")})
        self.assertGreater(pod["terminationGracePeriodSeconds"],
                           float(flag_value(args, "--stop-grace")))
        self.assertTrue(pod["securityContext"]["runAsNonRoot"])


class SlurmScriptsTest(unittest.TestCase):
    """The batch scripts are shell and pass only flags the binaries have (SlurmTest runs them)."""

    def test_scripts_parse_and_use_real_flags(self):
        for script, binary in [("ero-server.sbatch", "ero-server"),
                               ("ero-workers.sbatch", "ero-worker")]:
            path = os.path.join(SOURCE, "deploy", "slurm", script)
            subprocess.run(["bash", "-n", path], check=True)
            with open(path) as f:
                text = f.read()
            # The binary's arguments: what goes into args=(...) and args+=(...).
            calls = re.findall(r"args\+?=\(([^)]*)\)", text)
            self.assertTrue(calls, script)
            used = set(re.findall(r"(?<![A-Za-z-])(--[a-z][a-z0-9-]*)", " ".join(calls)))
            self.assertLessEqual(used, flags_of(binary), script)
            self.assertTrue(os.access(path, os.X_OK), f"{script} is not executable")


if __name__ == "__main__":
    if len(sys.argv) < 4:
        sys.exit(__doc__)
    BINARIES.update({"ero": sys.argv[1], "ero-server": sys.argv[2], "ero-worker": sys.argv[3]})
    unittest.main(argv=[sys.argv[0]] + sys.argv[4:], verbosity=2)
