"""What the documentation checks share: the column spec of a marker comment above a table.

A marker such as `<!-- figures: method=1 3=lmo-mini:acc15/acc30 -->` names the column that holds
a row's label (`method=1`, `row=1`) and, for each checked column, the table it comes from and the
fields it shows. `column_spec("method=1 3=lmo-mini:acc15/acc30", "method")` returns
`(1, {3: ("lmo-mini", ["acc15", "acc30"])})`; the label column defaults to 1.
"""


def column_spec(text, label_key):
    label_col, spec = 1, {}
    for item in text.split():
        key, _, value = item.partition("=")
        if key == label_key:
            label_col = int(value)
        else:
            table, _, fields = value.partition(":")
            spec[int(key)] = (table, fields.split("/"))
    return label_col, spec
