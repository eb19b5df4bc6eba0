"""The README's headline and results table against their render from the committed result files
(``results/readme_numbers.py``): a number edited by hand, or a result file changed without the
README, fails here with the row and column named."""

import importlib.util
import re
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
spec = importlib.util.spec_from_file_location("readme_numbers", ROOT / "results" / "readme_numbers.py")
readme_numbers = importlib.util.module_from_spec(spec)
spec.loader.exec_module(readme_numbers)
README = (ROOT / "README.md").read_text()


def test_every_number_of_the_readmes_results_table_and_headline_is_its_files():
    _, differences = readme_numbers.render(README)
    assert differences == [], "\n".join(differences) + "\n(python results/readme_numbers.py --write)"


def test_an_edited_table_number_is_named_by_row_and_column_and_the_render_restores_it():
    edited = README.replace("| 0.818 [0.807, 0.832] |", "| 0.819 [0.807, 0.832] |", 1)
    assert edited != README
    text, differences = readme_numbers.render(edited)
    assert differences == ["results table, REDQ, A1 test MELV: README '0.819 [0.807, 0.832]', "
                           "files '0.818 [0.807, 0.832]'"]
    assert text == README


def test_an_edited_headline_number_is_named():
    shown = re.search(r"reaches test MELV \*\*(\d\.\d{3})\*\*", README).group(1)
    wrong = f"{float(shown) + 0.01:.3f}"
    edited = README.replace(f"reaches test MELV **{shown}**", f"reaches test MELV **{wrong}**", 1)
    assert edited != README
    text, differences = readme_numbers.render(edited)
    assert differences == [f"headline, method test MELV: README {wrong}, files {shown}"] and text == README
