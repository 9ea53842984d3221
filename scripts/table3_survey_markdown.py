"""Print the Table 3 survey (docs/model.md) as a Markdown table.

Run: ``.venv/bin/python scripts/table3_survey_markdown.py``
"""

from vsikit.vsi.survey import table3_survey

SPEEDS = (50.0, 60.0, 70.0, 85.0)


def main() -> None:
    rows = table3_survey(SPEEDS)
    head = "| rock (top size) | feed P80 mm | " + " | ".join(
        f"{v:g} m/s P80 mm (% feed) / filler %" for v in SPEEDS) + " |"
    print(head)
    print("|" + "---|" * (2 + len(SPEEDS)))
    for i in range(0, len(rows), len(SPEEDS)):
        group = rows[i:i + len(SPEEDS)]
        cells = [f"{r['P80_mm']:.2f} ({r['P80_pct_of_feed']:.0f} %) / {r['filler_pct']:.2f}"
                 for r in group]
        print(f"| {group[0]['rock']} | {group[0]['feed_P80_mm']:.2f} | " + " | ".join(cells) + " |")


if __name__ == "__main__":
    main()
