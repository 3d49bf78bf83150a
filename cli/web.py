"""``mmagents app``: the local web page to set up a task, run the agents and watch them."""

from __future__ import annotations

from typing import Annotated

import typer

from .app import app, reports_errors


@app.command("app")
@reports_errors
def web_app(
    port: Annotated[int, typer.Option(help="TCP port on 127.0.0.1 (0: any free port).")] = 8765,
    open_browser: Annotated[
        bool, typer.Option("--open", help="Open the page in the default web browser.")
    ] = False,
    idle_cancel: Annotated[
        float,
        typer.Option(
            "--idle-cancel",
            help="Cancel a study nobody asked about (no poll of its page) for this long "
            "[s]; inf: never.",
        ),
    ] = 120.0,
) -> None:
    """Serve the app on http://127.0.0.1:PORT/ (this machine only) until Ctrl-C.

    The page runs solves and footstep studies with the same code as solve-target and
    study, and plays them in an embedded meshcat scene. A solve whose client closes its
    connection is cancelled, and so is a study nobody asks about for --idle-cancel
    seconds; Ctrl-C or SIGTERM cancels what runs and exits at once. Needs the app extra:
    pip install 'mmagents[app]'.
    """
    from mmagents.web import serve

    def ready(url: str) -> None:
        typer.echo(f"mmagents app: {url}  (Ctrl-C stops it)")
        if open_browser:
            import webbrowser

            webbrowser.open(url)

    try:
        serve(port, on_ready=ready, idle_cancel_s=idle_cancel)
    except KeyboardInterrupt:
        pass
