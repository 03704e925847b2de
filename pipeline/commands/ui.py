"""``dcg ui [CONFIG] [--port N]``: the mlflow UI on the configured store, with the addresses that open it right.

mlflow 3.18's UI chooses between its GenAI and model-training views from the page address
(``?workflowType=machine_learning``), else from a switch the browser keeps in its local storage,
else GenAI; nothing on the server or in the store changes that first choice (the experiment's
``mlflow.experimentKind`` tag is not read: see :mod:`pipeline.harness.tracking`). So this command
starts ``mlflow server`` on the config's ``mlflow.tracking_uri`` (as ``dcg train`` and ``dcg run``
resolve it: ``$MLFLOW_TRACKING_URI``, else the config, else ``mlruns/mlflow.db``), asks it over its
REST API for the experiments, and prints each one's model-training address and that of the
experiment's latest top-level run (``dcg run``'s ``pipeline`` run by default). Ctrl-C stops the
server and everything it started (it runs in its own process group; a watcher ends it if ``dcg``
itself is killed). A store that is already a server (``http://...``) is only asked and printed.
"""

from __future__ import annotations

import argparse
import sys
from typing import TYPE_CHECKING

from pipeline.commands import add_overrides, plain_text

if TYPE_CHECKING:
    from pipeline.harness.mlflow_server import ExperimentAddress

# the server's code is in pipeline.harness.mlflow_server, imported by run(): ``dcg --help`` imports
# this module, and urllib.request (http.client, email, ssl) and the dataclasses cost it milliseconds

#: the experiment listed first: ``dcg run``'s (configs/pipeline.yaml)
DEFAULT_EXPERIMENT = "dcg-pipeline"


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("ui", help="start the mlflow UI on the configured store and print the addresses "
                                  "that open its experiments in the model-training view",
                       description=plain_text(__doc__), formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("config", nargs="?", default=None,
                   help="training config YAML whose mlflow.tracking_uri names the store "
                        "(default: configs/default.yaml)")
    add_overrides(p, "override a config key, e.g. --set mlflow.tracking_uri=sqlite:////tmp/x.db (repeatable)")
    p.add_argument("--host", default="127.0.0.1", help="the interface the server listens on (default: 127.0.0.1)")
    p.add_argument("--port", type=int, default=5000,
                   help="the port (default: 5000, as mlflow ui; 0: a free one)")
    p.add_argument("--experiment", default=DEFAULT_EXPERIMENT,
                   help=f"the experiment listed first, with a note if the store lacks it "
                        f"(default: {DEFAULT_EXPERIMENT})")
    p.set_defaults(func=run)


def print_addresses(experiments: list[ExperimentAddress], first: str) -> None:
    if not experiments:
        print("the store has no experiments yet: `dcg run` or `dcg train` writes some")
    elif experiments[0].name != first:
        print(f"no experiment {first} in this store (`dcg run configs/pipeline.yaml` writes it)")
    for exp in experiments:
        print(f"experiment {exp.name}: {exp.url}")
        if exp.latest_run is not None:
            r = exp.latest_run
            print(f"  its latest run, {r.name} ({r.status.lower()}): {r.url}")
    sys.stdout.flush()


def run(args: argparse.Namespace) -> int:
    import tempfile
    from pathlib import Path

    from dcg.errors import ConfigError
    from pipeline.harness.interrupts import Terminated
    from pipeline.harness.mlflow_server import (
        UIError,
        experiment_addresses,
        free_port,
        log_tail,
        port_taken,
        sqlite_path,
        start_server,
        stop_server,
        wait_until_up,
    )
    from pipeline.harness.reaper import start_reaper
    from pipeline.harness.tracking import named_tracking_uri
    from train.config import load_train_config

    cfg = load_train_config(args.config, args.overrides)
    uri = named_tracking_uri(cfg["mlflow"]["tracking_uri"])
    if uri.startswith(("http://", "https://")):      # already a server: ask it, start nothing
        print(f"mlflow UI of the server {uri} (already running), in the model-training view:")
        try:
            print_addresses(experiment_addresses(uri, args.experiment), args.experiment)
        except UIError as e:
            raise ConfigError(f"mlflow.tracking_uri {uri}: {e}") from None
        return 0
    db = sqlite_path(uri)
    if db is not None and not db.is_file():
        raise ConfigError(f"mlflow.tracking_uri {uri}: no store at {db} (`dcg run` or `dcg train` writes one; "
                          f"or --set mlflow.tracking_uri=sqlite:////path/to/mlflow.db)")
    port = free_port(args.host) if args.port == 0 else args.port
    if port_taken(args.host, port):
        raise ConfigError(f"--port {port}: something already listens on {args.host}:{port} (another mlflow "
                          f"ui?); stop it, or pick another port (--port 0: a free one)")
    base = f"http://{args.host}:{port}"
    log = Path(tempfile.gettempdir()) / f"dcg-ui-{port}.log"
    print(f"dcg ui: starting mlflow server on {uri} at {base} (a few seconds; its log: {log})",
          file=sys.stderr, flush=True)
    server = start_server(uri, args.host, port, log)
    stopped_cleanly = False
    start_reaper([server.pid])       # ends the server if dcg itself is killed (kill -9)
    try:
        try:
            wait_until_up(base, server, log)
            print(f"mlflow UI on {uri} at {base} (server pid {server.pid}); Ctrl-C stops it. "
                  f"Model-training view:")
            print_addresses(experiment_addresses(base, args.experiment), args.experiment)
        except UIError as e:
            raise ConfigError(str(e)) from None
        status = server.wait()
        raise ConfigError(f"mlflow server exited with status {status}; its log ({log}) ends:\n{log_tail(log)}")
    except KeyboardInterrupt:        # Ctrl-C is how the UI is meant to stop
        print("dcg ui: stopping the mlflow server", file=sys.stderr)
        stopped_cleanly = True
        return 0
    except Terminated:
        stopped_cleanly = True
        raise
    finally:
        stop_server(server)     # the watcher sees this process end, finds nothing left and exits
        if stopped_cleanly:     # a failed server's log stays, for the error message that names it
            log.unlink(missing_ok=True)
