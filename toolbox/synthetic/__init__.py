"""The synthetic domain: ConSeqOpt's grouped benchmark problem behind the domain protocol.

It lets the whole pipeline (store, executors, report) run in seconds without a robot, and is
the quick scenario for trying the toolbox (``scenarios/quickstart_synthetic.yaml``).
"""
