# GET-Zero's dataset splits (distill/cfg/dataset/LeapHandRot.yaml).
# train: hands with experts used for distillation; new_graph: unseen connectivity (GET-Zero also uses
# it for checkpoint selection); new_geo: link extensions of train hands; new_graph_geo: extensions of new_graph hands.
train: ["001", "002", "003", "006", "007", "008", "009", "010", "011", "012", "013", "014", "021", "022", "023", "026", "051", "056", "095", "103", "119", "120", "121", "123", "124", "125", "126", "127", "129", "130", "131", "132", "134", "140", "141", "144", "154", "164", "165", "169", "174", "189", "194", "221"]
new_graph: ["004", "024", "046", "071", "098", "122", "139", "142", "200", "204"]
new_geo: ["590", "596", "602", "603", "605", "611", "613", "614", "618", "633"]
# validation: train-split hands held out of training in the `paper` split set; every choice (round, epoch,
# regulariser) is made on them, never on a test category. 014 022 095 125 have experts (held out): together the
# whole thumb (014 022 095), the 3-joint thumb (125), a removed middle finger (022 095) and a 1-joint stub (014's
# ring, 095's index), each leaving a sibling design in training (021 023 140; 009 127 132; 194). 141 164 165 189
# (3-joint thumb, no middle finger) have no expert meeting the bar, so no demos: scoring a student needs none.
validation: ["014", "022", "095", "125", "141", "164", "165", "189"]
new_graph_geo: ["580", "581", "582", "583", "584", "585", "586", "587", "588", "589"]
# more_graphs: graph variants (001-236) that no split above names, to train on beyond the paper's train hands: the
# first 16 of numpy.random.default_rng(0).permutation of those 182 ids, drawn before any was trained or scored. A
# hand trains only once its expert meets the bar; its expert starts from a training hand's lineage (warm_start.py).
more_graphs: ["137", "197", "190", "235", "222", "005", "218", "064", "093", "226", "196", "116", "019", "091", "077", "143"]

# Split sets an experiment takes (lerobot-get experiment table1 --split-set). `paper` is the paper's lists,
# its train hands those with a shipped expert meeting the bar, less the validation hands.
# `paper_more_graphs` is `paper` with the more_graphs hands that have an expert added to train (beyond the paper).
# `cpu_scale` keeps the paper's ids but trains only on the train hands that have a shipped expert meeting the
# bar (read when an experiment starts, and recorded in its results); its new_geo is GET-Zero's own random
# extension of each of those hands (590 + the hand's index in the train list above, random_extensions.yaml).
split_sets:
  paper: {train: train with expert, validation: validation, new_graph: new_graph, new_geo: new_geo, new_graph_geo: new_graph_geo}
  paper_more_graphs: {train: train and more_graphs with expert, validation: validation, new_graph: new_graph, new_geo: new_geo, new_graph_geo: new_graph_geo}
  cpu_scale: {train: train with expert, validation: none, new_graph: new_graph, new_geo: extensions of train, new_graph_geo: new_graph_geo}
