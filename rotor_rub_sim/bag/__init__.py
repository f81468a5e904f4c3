"""rosbag2 directories (metadata.yaml + MCAP): writing, reading, info, recovery,
direct recording of a simulation without DDS, and the offline analysis of a bag.

One concern per module: :mod:`.metadata` (what a bag is: constants, topics,
statistics, metadata.yaml), :mod:`.writer`, :mod:`.reader`, :mod:`.info`,
:mod:`.recover`; :mod:`.direct` and :mod:`.analysis` build on them. The bag
format API is re-exported here (``from rotor_rub_sim.bag import BagWriter``).
"""
from rotor_rub_sim.bag.info import BagInfo, bag_info, continuity, info_text, verify_bag
from rotor_rub_sim.bag.metadata import (BagError, FileStats, TopicSpec, bag_metadata, mcap_files,
                                        offered_qos, write_metadata)
from rotor_rub_sim.bag.reader import BagMessage, read_bag
from rotor_rub_sim.bag.recover import RecoveredFile, Recovery, recover
from rotor_rub_sim.bag.writer import BagWriter

__all__ = ["BagError", "BagInfo", "BagMessage", "BagWriter", "FileStats", "RecoveredFile",
           "Recovery", "TopicSpec", "bag_info", "bag_metadata", "continuity", "info_text",
           "mcap_files", "offered_qos", "read_bag", "recover", "verify_bag", "write_metadata"]
