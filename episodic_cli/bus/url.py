"""A broker URL shown without its password: what the bus and the CLI may print or log.

The bus names a URL in its own errors (`connect` refusing what is not a broker URL), so the
redaction lives here, below the CLI, which uses it for everything it prints and logs
(cli/broker_url.py: where a URL comes from, and the log filter).

Only the standard library is imported here: this is on the CLI's start path.
"""

from __future__ import annotations

from urllib.parse import unquote, urlsplit

HIDDEN = "***"


def password_of(url: str) -> str | None:
    """The password in the URL's user part, if it has one (as written and unquoted)."""
    try:
        parts = urlsplit(url)
    except ValueError:
        return None
    userinfo, at, _ = parts.netloc.rpartition("@")
    if not at or ":" not in userinfo:
        return None
    password = userinfo.split(":", 1)[1]
    return password or None


def redact(url: str) -> str:
    """The URL with its password replaced by ***: what may be printed or logged."""
    password = password_of(url)
    if password is None:
        return url
    parts = urlsplit(url)
    userinfo, _, host = parts.netloc.rpartition("@")
    user = userinfo.split(":", 1)[0]
    return parts._replace(netloc=f"{user}:{HIDDEN}@{host}").geturl()


def scrub(text: str, url: str | None) -> str:
    """`text` with the URL's password taken out wherever it appears (raw or unquoted)."""
    if url is None:
        return text
    password = password_of(url)
    if password is None:
        return text
    text = text.replace(url, redact(url))
    for secret in {password, unquote(password)}:
        if len(secret) >= 3:  # a one-letter password would blank out ordinary words
            text = text.replace(secret, HIDDEN)
    return text
