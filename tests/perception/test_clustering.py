"""Perception on the simulator's descriptors: clusters match the true categories."""

import numpy as np
import pytest

from langboot.data.descriptors import COLUMNS, PERCEIVED_NODES
from langboot.perception import name_clusters, perceive
from langboot.world import SensorModel, read_descriptors, simulate, write_descriptors

PROTOTYPES = SensorModel().prototype_table()


@pytest.fixture(scope="module")
def perception(simulation):
    actions = [r["Action"] for r in simulation.records]
    return perceive(simulation.descriptors, actions, prototypes=PROTOTYPES, random_state=0)


def test_descriptor_shapes(simulation):
    for node in PERCEIVED_NODES:
        assert simulation.descriptors[node].shape == (254, len(COLUMNS[node]))
    hist = simulation.descriptors["Color"]
    assert np.allclose(hist.sum(axis=1), 1.0) and (hist >= 0).all()
    assert simulation.descriptors.matrix().shape == (254, 27)


def test_descriptors_round_trip(tmp_path, simulation):
    path = tmp_path / "descriptors.txt"
    write_descriptors(simulation.descriptors, simulation.ids, path)
    ids, back = read_descriptors(path)
    assert ids == simulation.ids
    assert np.allclose(back.matrix(), simulation.descriptors.matrix(), rtol=1e-5, atol=1e-6)


def test_clusters_match_the_true_categories(perception, simulation):
    report = perception.report(simulation.records)
    for s in report.scores:
        assert s.n_found == s.n_true, s
        assert s.ari > 0.9, s
        assert s.agreement > 0.95, s
    # Measured (seed 0): ARI 1.0 everywhere but Size, 0.979 (agreement 0.992). The floors
    # above sit 0.08 and 0.04 below. What does not depend on the seed: the groups the
    # sensors separate by several standard deviations are recovered at least as well as
    # Size, whose log-normal bounding-box axes overlap between neighbouring sizes.
    for node in ("Color", "Shape", "HandVel", "Contact"):
        assert report[node].ari >= report["Size"].ari, node


def test_perceived_records_use_the_schema_values(perception, simulation):
    from langboot.data import Dataset, Schema

    aff = Schema.paper().subschema(Schema.paper().affordance_names)
    ds = Dataset.from_records(aff, ([r[n] for n in aff.names] for r in perception.records))
    assert ds.n_examples == 254
    assert [r["Action"] for r in perception.records] == [r["Action"] for r in simulation.records]


def test_noisier_sensors_lower_the_agreement():
    noisy = simulate(254, seed=0, descriptors=True, sensors=SensorModel(size_sd=0.25, speed_sd=0.5))
    p = perceive(noisy.descriptors, [r["Action"] for r in noisy.records], prototypes=PROTOTYPES, random_state=0)
    rep = p.report(noisy.records)
    assert rep["Size"].ari < 0.9


def test_name_clusters_one_to_one_then_nearest():
    protos = np.array([[0.0], [10.0], [20.0]])
    assert name_clusters(np.array([[19.0], [1.0], [9.0]]), protos).tolist() == [2, 0, 1]
    # four clusters for three values: the extra one takes its nearest value's name
    assert name_clusters(np.array([[0.0], [10.0], [20.0], [12.0]]), protos).tolist() == [0, 1, 2, 1]


def test_bad_inputs(simulation):
    with pytest.raises(ValueError, match="got 3 actions for 254 experiments"):
        perceive(simulation.descriptors, ["grasp"] * 3, prototypes=PROTOTYPES)
    with pytest.raises(ValueError, match="unknown actions"):
        perceive(simulation.descriptors, ["kick"] * 254, prototypes=PROTOTYPES)
    with pytest.raises(ValueError, match="max_dims of perceive must be a positive integer"):
        perceive(simulation.descriptors, [r["Action"] for r in simulation.records], prototypes=PROTOTYPES, max_dims=0)
    with pytest.raises(ValueError, match="the parameter pixels of SensorModel"):
        SensorModel(pixels=1)


def test_new_experiences_take_the_symbols_the_clusters_gave_the_old(perception, simulation):
    """The fitted clusters perceive an experience as k-means labelled it (nearest centre)."""
    desc = simulation.descriptors
    for i in range(0, len(desc), 7):
        row = {n: desc[n][i] for n in PERCEIVED_NODES}
        got = perception.symbols(row)
        assert got == {n: perception.records[i][n] for n in PERCEIVED_NODES}
    assert set(perception.clusters) == set(PERCEIVED_NODES)
    assert perception.clusters["Color"].components is not None and perception.clusters["Contact"].components is None


def test_fitted_clusters_perceive_with_numpy_as_scikit_learn_does(simulation):
    """NodeClusters keeps the fitted arrays: its projection is PCA.transform's and its
    nearest centre XMeans.predict's, to the last bit."""
    from sklearn.decomposition import PCA

    from langboot.perception import NodeClusters, XMeans, transform

    raw = simulation.descriptors["Color"]
    pca = PCA(n_components=3, random_state=0).fit(transform("Color", raw))
    Z = pca.transform(transform("Color", raw))
    xm = XMeans(random_state=0).fit(Z)
    names = tuple(f"c{k}" for k in range(xm.n_clusters_))
    nc = NodeClusters("Color", xm.cluster_centers_, names, mean=pca.mean_, components=pca.components_)
    assert np.array_equal(nc.embed(raw), Z)
    assert nc.predict(raw) == tuple(names[k] for k in xm.predict(Z))
    assert not nc.centers.flags.writeable and not nc.components.flags.writeable


def test_node_clusters_bad_inputs():
    from langboot.perception import NodeClusters

    centers = np.zeros((2, 3))
    with pytest.raises(ValueError, match="1 names for 2 cluster centres"):
        NodeClusters("Color", centers, ("a",))
    with pytest.raises(ValueError, match="give both mean and components"):
        NodeClusters("Color", centers, ("a", "b"), mean=np.zeros(16))
    nc = NodeClusters("Color", centers, ("a", "b"), mean=np.zeros(16), components=np.eye(3, 16))
    with pytest.raises(ValueError, match="the Color descriptors have 4 columns; the clusters were fitted on 16"):
        nc.predict(np.ones((1, 4)))
    with pytest.raises(ValueError, match="the Contact descriptors have 2 columns; the clusters were fitted on 3"):
        NodeClusters("Contact", centers, ("a", "b")).predict(np.ones((1, 2)))


@pytest.mark.parametrize("bad, message, where", [
    ("x1", "not a number: 'x1'", (3, 3)),
    ("nan", "not a finite number: 'nan'", (3, 3)),
    ("-inf", "not a finite number: '-inf'", (3, 3)),
])
def test_a_bad_descriptor_is_named_by_line_and_column_the_first_in_row_order(tmp_path, simulation, bad, message,
                                                                              where):
    from langboot.errors import DataFormatError

    path = tmp_path / "descriptors.txt"
    write_descriptors(simulation.descriptors, simulation.ids, path)
    lines = path.read_text().splitlines()
    cells = lines[2].split("\t")
    cells[2] = bad  # line 3, column 3 (the id is column 1)
    lines[2] = "\t".join(cells)
    later = lines[5].split("\t")
    later[1] = "oops"  # a later row's fault is not the one reported
    lines[5] = "\t".join(later)
    path.write_text("\n".join(lines) + "\n")
    with pytest.raises(DataFormatError, match=message) as err:
        read_descriptors(path)
    assert (err.value.line, err.value.column) == where
