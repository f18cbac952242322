"""`concepts import-spco` on small SpCoDataset-layout folders written here, the default model against the
paper's on a log whose utterances share their function words across places, and the queries that refuse
words naming no place."""

import json
import os

import numpy as np
import pytest

from sceneman_cli.concepts.model import PAPER, SpatialConcepts
from sceneman_cli.concepts.steps import Step

from .test_concepts_hostile import fifo_that_cannot_hang, one_error_line

NAMES = ("だいどころ", "げんかん", "しんしつ")
TEMPLATES = ("{} だ よ", "ここ が {}", "ここ わ {} です", "{} に き まし た", "この ばしょ の なまえ わ {}",
             "こちら が {} に なり ます")  # fmt: skip
CENTRES = ((0.0, 0.0), (4.0, 0.5), (2.0, 4.0))


def teaching_log(per_place: int = 12, seed: int = 0):
    """Every step taught: the place's name inside one of the templates that every place shares."""
    rng = np.random.default_rng(seed)
    rows = []
    for place, (name, centre) in enumerate(zip(NAMES, CENTRES, strict=True)):
        for i in range(per_place):
            x, y = np.asarray(centre) + rng.normal(0, 0.6, 2)
            rows.append((float(x), float(y), TEMPLATES[i % len(TEMPLATES)].format(name), place))
    return rows


def write_real_robot_log(folder, rows, features=True):
    """albertB's layout: x,y without a last newline, Shift-JIS words, places365 features per step."""
    folder.mkdir(parents=True)
    (folder / "Data_position_Xt.csv").write_text("\n".join(f"{x},{y}" for x, y, _, _ in rows))
    words = "".join(f"{w}\n" for _, _, w, _ in rows)
    (folder / "Data_words_morphological_segment_jp.csv").write_bytes(words.encode("cp932"))
    (folder / "Correct_categorize_Ct.csv").write_text(",".join(str(p) for *_, p in rows) + "\n")
    if features:
        (folder / "img_feature" / "places365").mkdir(parents=True)
        for t, (*_, place) in enumerate(rows, start=1):
            values = np.full(365, 1e-4)
            values[place] = 3.0
            text = ",".join(f"{v:g}" for v in values)
            (folder / "img_feature" / "places365" / f"ft{t}.csv").write_text(text)
    return folder


def read_jsonl(path):
    return [json.loads(line) for line in path.read_text().splitlines()]


def test_a_real_robot_log_becomes_labelled_steps(cli, tmp_path):
    rows = teaching_log(per_place=4)
    folder = write_real_robot_log(tmp_path / "robot", rows)
    out = tmp_path / "steps.jsonl"
    result = cli("concepts", "import-spco", folder, "-o", out)
    assert result.exit_code == 0, result.stderr
    assert "12 steps, 12 with words, 3 places" in result.stderr
    steps = read_jsonl(out)
    assert [s["t"] for s in steps] == list(range(1, 13))
    assert [s["place"] for s in steps] == [str(p) for *_, p in rows]
    assert [s["words"][0] for s in steps] == [w for _, _, w, _ in rows]
    assert np.allclose([[s["x"], s["y"]] for s in steps], [r[:2] for r in rows], atol=1e-9)
    first = steps[0]["objects"]
    assert sum(first.values()) == pytest.approx(1.0) and max(first, key=first.get) == "places365:0"
    Step.model_validate(steps[0])


def test_a_simulated_home_in_centimetres_and_a_set_of_homes_sharing_one_script(cli, tmp_path):
    home = tmp_path / "sigverse2"
    home.mkdir()
    (home / "Data_position_X_To.csv").write_text("50,155.0,-3.0\n133,186.0,-393.5\n210,-84.0,-383.5\n")
    (home / "Data_words_jp.csv").write_text("げんかん だ よ\nここ が げんかん\nだいどころ です\n")
    (home / "Correct_categorize_Ct.csv").write_bytes(b"0,0,1\r\n")
    out = tmp_path / "v2.jsonl"
    assert cli("concepts", "import-spco", home, "--scale", "0.01", "-o", out).exit_code == 0
    steps = read_jsonl(out)
    assert np.allclose([[s["x"], s["y"]] for s in steps], [[1.55, -0.03], [1.86, -3.935], [-0.84, -3.835]])
    assert [s["place"] for s in steps] == ["0", "0", "1"] and steps[2]["objects"] is None

    # SIGVerse 3: the script and the truth one level up, one classifier file per step named <a> (<b>)
    homes = tmp_path / "3LDK_small"
    (homes / "3LDK_01" / "position").mkdir(parents=True)
    script = ["だいどころ だ よ"] * 11 + ["しんしつ です"]
    (homes / "SpCoSLAM_human.csv").write_bytes("".join(f"{u}\n" for u in script).encode("cp932"))
    (homes / "Ct_correct.csv").write_text(",".join(["0"] * 11 + ["1"]))
    (homes / "3LDK_01" / "position" / "position_AURO.csv").write_text(
        "".join(f"{t * 0.1:.1f},1.0\n" for t in range(12))
    )
    views = homes / "3LDK_01" / "googlenet_prob_AURO"
    views.mkdir()
    for t in range(12):  # 1 (1) ... 1 (10), 2 (1), 2 (2): numeric order, not the names' text order
        values = ["0"] * 1000
        values[t] = "7"
        (views / f"{t // 10 + 1} ({t % 10 + 1}).csv").write_text("\n".join(values) + "\n")
    out = tmp_path / "home.jsonl"
    result = cli("concepts", "import-spco", homes / "3LDK_01", "-o", out)
    assert result.exit_code == 0, result.stderr
    steps = read_jsonl(out)
    assert [s["objects"] for s in steps] == [{f"googlenet:{t}": 1.0} for t in range(12)]
    assert steps[-1]["words"] == ["しんしつ です"] and steps[-1]["place"] == "1"


def write_home_grouped_by_place(home):
    """SIGVerse 2's layout: positions in time order, words and truth grouped by place, and the file that
    names each step's place code."""
    home.mkdir()
    (home / "Data_position_X_To.csv").write_text("50,0.0,0.0\n133,400.0,0.0\n210,10.0,0.0\n234,390.0,5.0\n")
    (home / "test000_HTW.csv").write_text("ge,50\nkt,133\nge,210\nkt,234\n")
    (home / "Data_words_jp.csv").write_text(
        "げんかん だ よ\nここ が げんかん\nきっちん です\nきっちん だ よ\n"
    )
    (home / "Correct_categorize_Ct.csv").write_text("0,0,1,1")
    return home


def test_a_log_grouped_by_place_is_paired_by_its_step_codes(cli, tmp_path):
    home = write_home_grouped_by_place(tmp_path / "sigverse2")
    out = tmp_path / "v2.jsonl"
    result = cli("concepts", "import-spco", home, "--scale", "0.01", "--place-codes", "ge,kt", "-o", out)
    assert result.exit_code == 0, result.stderr
    steps = read_jsonl(out)
    assert [s["t"] for s in steps] == [1, 2, 3, 4] and [s["x"] for s in steps] == pytest.approx(
        [0, 4, 0.1, 3.9]
    )
    assert [s["words"][0] for s in steps] == [
        "げんかん だ よ",
        "きっちん です",
        "ここ が げんかん",
        "きっちん だ よ",
    ]
    assert [s["place"] for s in steps] == ["0", "1", "0", "1"]

    line = one_error_line(cli("concepts", "import-spco", home, "-o", out))
    assert "test000_HTW.csv" in line and "give --place-codes" in line and "ge,kt" in line
    line = one_error_line(cli("concepts", "import-spco", home, "--place-codes", "ge,tv", "-o", out))
    assert "--place-codes: expected each of ge,kt once" in line
    (home / "test000_HTW.csv").write_text("ge,50\nkt,133\nge,211\nkt,234\n")
    line = one_error_line(cli("concepts", "import-spco", home, "--place-codes", "ge,kt", "-o", out))
    assert "test000_HTW.csv:3: step index 211" in line
    robot = write_real_robot_log(tmp_path / "robot", teaching_log(per_place=1), features=False)
    line = one_error_line(cli("concepts", "import-spco", robot, "--place-codes", "ge,kt", "-o", out))
    assert "no *_HTW.csv" in line


def test_headings_and_features_counted_from_zero(cli, tmp_path):
    folder = write_real_robot_log(tmp_path / "robot", teaching_log(per_place=1), features=False)
    (folder / "Data_position_Xt.csv").write_text("1.5,2.0,0.5\n0.5,2.0,-1.0\n3.0,1.0,3.1\n")
    (folder / "img_feature" / "places205").mkdir(parents=True)
    for t in range(3):
        (folder / "img_feature" / "places205" / f"ft{t}.csv").write_text("0,1" if t == 2 else "1,0")
    out = tmp_path / "steps.jsonl"
    assert cli("concepts", "import-spco", folder, "-o", out).exit_code == 0
    steps = read_jsonl(out)
    assert [s["theta"] for s in steps] == pytest.approx([0.5, -1.0, 3.1]) and steps[0]["x"] == 1.5
    assert [s["objects"] for s in steps] == [{"places205:0": 1.0}, {"places205:0": 1.0}, {"places205:1": 1.0}]


@pytest.mark.parametrize(
    ("damage", "expected"),
    [
        (lambda f: (f / "Correct_categorize_Ct.csv").write_text("0,1"), "2 entries for the 12 steps"),
        (lambda f: (f / "Data_position_Xt.csv").write_text("1,nan\n"), "'nan' is not a finite number"),
        (lambda f: (f / "Data_position_Xt.csv").write_text("1,2,3,4\n"), "or x,y,theta (got 4"),
        (lambda f: (f / "Data_position_Xt.csv").write_text("1e300,2\n"), "within ±1e+06 m"),
        (lambda f: (f / "Data_words_morphological_segment_jp.csv").write_bytes(b"\x82\xff\n" * 12),
         "neither UTF-8 nor Shift-JIS"),
        (lambda f: (f / "img_feature" / "places365" / "ft3.csv").write_text("0.5,-0.1"), "must be >= 0"),
        (lambda f: (f / "img_feature" / "places365" / "ft3.csv").unlink(), "feature files for 12 steps"),
    ],
)  # fmt: skip
def test_damaged_folders_are_one_line_exit_2(cli, tmp_path, damage, expected):
    folder = write_real_robot_log(tmp_path / "robot", teaching_log(per_place=4))
    damage(folder)
    out = tmp_path / "steps.jsonl"
    line = one_error_line(cli("concepts", "import-spco", folder, "-o", out))
    assert expected in line and not out.exists()


def test_hostile_paths_are_refused(cli, tmp_path):
    folder = write_real_robot_log(tmp_path / "robot", teaching_log(per_place=4), features=False)
    positions = folder / "Data_position_Xt.csv"
    line = one_error_line(cli("concepts", "import-spco", folder, "-o", positions))
    assert "is also an input" in line and positions.read_text().count("\n") == 11
    assert "not found" in one_error_line(cli("concepts", "import-spco", tmp_path / "none", "-o", "-"))
    assert "no Data_position_Xt.csv" in one_error_line(cli("concepts", "import-spco", tmp_path, "-o", "-"))
    assert "--scale" in one_error_line(cli("concepts", "import-spco", folder, "--scale", "nan", "-o", "-"))
    positions.unlink()
    with fifo_that_cannot_hang(positions):
        assert "expected a regular file" in one_error_line(cli("concepts", "import-spco", folder, "-o", "-"))
    os.unlink(positions)


def _ari(model, rows):
    from sklearn.metrics import adjusted_rand_score

    return adjusted_rand_score([p for *_, p in rows], model.assignments_)


def test_the_default_model_groups_by_the_place_name_where_the_paper_model_splits():
    """Function words shared by every place: the background distribution takes them; the paper's model
    lets them, and its centimetre-sized position prior, split the places."""
    rows = teaching_log()
    steps = [Step(t=i, x=x, y=y, words=[w]) for i, (x, y, w, _) in enumerate(rows)]
    models = [SpatialConcepts(random_state=seed).fit(steps) for seed in (0, 1)]
    default = [_ari(model, rows) for model in models]
    paper = [_ari(SpatialConcepts(n_iter=40, random_state=seed, **PAPER).fit(steps), rows) for seed in (0, 1)]
    assert min(default) > 0.8 and max(paper) < min(default) - 0.2
    model = models[0]
    informative = dict(zip(model.vocabulary_, model.informative_tokens(), strict=True))
    assert all(informative[name] for name in NAMES) and not informative["ここ"]


def test_queries_refuse_words_that_name_no_place(cli, tmp_path):
    rows = teaching_log()
    steps = tmp_path / "steps.jsonl"
    steps.write_text("".join(json.dumps({"t": i, "x": x, "y": y, "words": [w]}) + "\n"
                             for i, (x, y, w, _) in enumerate(rows)))  # fmt: skip
    model = tmp_path / "m.npz"
    assert cli("concepts", "fit", steps, "-o", model, "--iterations", 40, "-q").exit_code == 0
    line = one_error_line(cli("concepts", "where", "--word", "ここ が", "-m", model), status=1)
    assert "no known place word in 'ここ が'" in line
    line = one_error_line(cli("concepts", "what", "だいどこる", "-m", model), status=1)
    assert "no known place word in 'だいどこる'" in line and "did you mean" in line and "だいどころ" in line
    found = cli("concepts", "where", "--word", "ここ が げんかん", "-m", model)
    assert found.exit_code == 0 and "ignored: ここ, が" in found.stderr
    goal = json.loads(found.stdout)["goal"]
    assert np.hypot(goal["x"] - CENTRES[1][0], goal["y"] - CENTRES[1][1]) < 1.0


def test_the_experiment_scores_every_model_and_baseline_on_a_labelled_log():
    from sceneman_cli.concepts.experiments import KMEANS, NEAREST, SPCO_MODELS, spco_run

    rows = teaching_log(per_place=8)
    steps = [Step(t=i, x=x, y=y, words=[w], place=NAMES[p]) for i, (x, y, w, p) in enumerate(rows)]
    run = spco_run(steps, seed=0, n_iter=20)
    for name in (*SPCO_MODELS, KMEANS):
        assert -1 <= run[name]["ari"] <= 1 and 0 <= run[name]["nmi"] <= 1 and run[name]["places"] == 3
    assert run[KMEANS]["clusters"] == 3 and run[KMEANS]["ari"] > 0.5  # the places lie apart
    for name in ("default", "paper", NEAREST):
        assert 0 <= run[name]["name_accuracy"] <= 1
