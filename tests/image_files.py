"""Reading back what tetherflow writes into image files (for the figure tests): a PDF's document information."""


def pdf_string(blob: bytes, key: bytes) -> str:
    """The literal string after ``key`` in a PDF's document information (balanced parentheses, escapes undone)."""
    i = blob.index(key + b" (") + len(key) + 2
    out, depth = bytearray(), 1
    while True:
        c = blob[i]
        if c == 0x5C:  # backslash: the next byte is literal
            out.append(blob[i + 1])
            i += 2
            continue
        depth += (c == 0x28) - (c == 0x29)
        if depth == 0:
            return out.decode("latin-1")
        out.append(c)
        i += 1
