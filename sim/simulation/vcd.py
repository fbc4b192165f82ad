"""Cutting a window of cycles out of a VCD file, for simulators that can only dump a whole run."""

import re


__all__ = ["trim_vcd"]

_UNITS = {"s": 1.0, "ms": 1e-3, "us": 1e-6, "ns": 1e-9, "ps": 1e-12, "fs": 1e-15}


def trim_vcd(src, dst, first_s, last_s):
    """Copy ``src`` to ``dst`` keeping only the changes in [first_s, last_s] seconds; the values
    in force at ``first_s`` are dumped at its start, so every signal is defined in the window."""
    with open(src) as f:
        text = f.read()
    header, _, body = text.partition("$enddefinitions")
    body_head, _, body = body.partition("$end")
    match = re.search(r"\$timescale\s*(\d+)\s*(\w+)\s*\$end", header)
    scale = int(match.group(1)) * _UNITS[match.group(2)] if match else 1e-12
    first, last = round(first_s / scale), round(last_s / scale)
    state = {}
    kept = []
    now = 0
    for line in body.splitlines():
        line = line.strip()
        if not line or line.startswith("$"):
            continue
        if line.startswith("#"):
            now = int(line[1:])
            if first <= now <= last:
                kept.append(line)
            continue
        if now < first:
            ident = line[1:] if line[0] in "01xzXZ" else line.split()[-1]
            state[ident] = line
        elif now <= last:
            kept.append(line)
    with open(dst, "w") as f:
        f.write(header + "$enddefinitions" + body_head + "$end\n")
        f.write(f"#{first}\n$dumpvars\n")
        f.writelines(v + "\n" for v in state.values())
        f.write("$end\n")
        f.writelines(line + "\n" for line in kept if line != f"#{first}")
