#!/usr/bin/env python3
"""spinner-view: shows a study's replay (docs/replay.md) in the browser viewer (tools/viewer).

  spinner-view DIR [--port N]       serves the page and DIR/replay on 127.0.0.1 (a free port
                                    unless --port) and prints the URL to open; Ctrl-C stops it
  spinner-view DIR --html FILE      writes FILE, one self-contained HTML file (the page, three.js
                                    and the replay inlined) that opens from disk with no server
  spinner-view --live ws://127.0.0.1:PORT/live [--port N]
                                    serves the page in live mode on that stream

The page is the assembled one beside this program: ../share/spinner/viewer (the build tree and
the install have the same layout), or $SPINNER_VIEWER_PAGE. Standard library only.

The self-contained file maps every module of the page's importmap to a data: URL (three.js's
relative import of three.core.js becomes the bare "three/core", mapped the same way) and puts the
replay's files into <script type="application/octet-stream" id="replay:NAME"> elements (base64;
the manifest as JSON), which the page reads instead of fetching.
"""

import argparse
import base64
import functools
import http.server
import json
import os
import re
import sys
import urllib.parse

PROG = 'spinner-view'


class UserError(Exception):
    """Bad input: printed as `spinner-view: message`, exit status 2."""


def page_dir():
    d = os.environ.get('SPINNER_VIEWER_PAGE') or os.path.join(
        os.path.dirname(os.path.realpath(__file__)), '..', 'share', 'spinner', 'viewer')
    d = os.path.normpath(d)
    if not os.path.isfile(os.path.join(d, 'index.html')):
        raise UserError(f'the viewer page is not at {d} (no index.html; build the spinner_viewer_page '
                        'target, or set SPINNER_VIEWER_PAGE)')
    return d


def replay_dir(study_dir):
    replay = os.path.join(study_dir, 'replay')
    manifest = os.path.join(replay, 'manifest.json')
    if not os.path.isdir(study_dir):
        raise UserError(f'{study_dir} is not a folder')
    if not os.path.isfile(manifest) and os.path.isfile(os.path.join(study_dir, 'manifest.json')):
        raise UserError(f'{study_dir} has no replay/manifest.json; it is a replay folder itself: '
                        f'give the folder that holds it ({os.path.dirname(os.path.abspath(study_dir))})')
    if not os.path.isfile(manifest):
        raise UserError(f'{study_dir} has no replay/manifest.json (was the study run with '
                        'replay.enabled: false?)')
    return replay


def parse_port(text):
    try:
        port = int(text)
    except ValueError:
        port = -1
    if not 0 <= port <= 65535:
        raise UserError(f'--port: "{text}" is not a port (0 for a free one, else 1-65535)')
    return port


class Handler(http.server.SimpleHTTPRequestHandler):
    """The page at /, the replay folder (if any) at /replay/."""

    extensions_map = {**http.server.SimpleHTTPRequestHandler.extensions_map,
                      '.js': 'text/javascript', '.bin': 'application/octet-stream',
                      '.json': 'application/json'}

    def __init__(self, *args, page, replay, **kwargs):
        self.page = page
        self.replay = replay
        super().__init__(*args, directory=page, **kwargs)

    def translate_path(self, path):
        parts = urllib.parse.urlsplit(path).path
        if self.replay and (parts == '/replay' or parts.startswith('/replay/')):
            # As the base class does for the page: '..', '.' and empty words are dropped.
            words = [w for w in urllib.parse.unquote(parts[len('/replay'):]).split('/')
                     if w not in ('', '.', '..') and os.sep not in w]
            return os.path.join(self.replay, *words)
        return super().translate_path(path)

    def end_headers(self):
        self.send_header('Cache-Control', 'no-store')
        super().end_headers()

    def log_message(self, format, *args):  # noqa: A002 (the base class's name)
        pass


def serve(page, replay, port, query):
    handler = functools.partial(Handler, page=page, replay=replay)
    try:
        server = http.server.ThreadingHTTPServer(('127.0.0.1', port), handler)
    except OSError as e:
        raise UserError(f'cannot listen on 127.0.0.1:{port}: {e.strerror}')
    url = f'http://127.0.0.1:{server.server_address[1]}/{query}'
    what = f'the replay {replay}' if replay else 'the live view'
    print(f'{PROG}: serving {what} on {url}', flush=True)
    try:
        server.serve_forever()
    except KeyboardInterrupt:
        pass
    finally:
        server.server_close()


def data_url(mime, data):
    return f'data:{mime};base64,{base64.b64encode(data).decode("ascii")}'


def read(path):
    with open(path, 'rb') as f:
        return f.read()


def self_contained_html(page, replay):
    html = read(os.path.join(page, 'index.html')).decode('utf-8')
    m = re.search(r'<script type="importmap">(.*?)</script>', html, re.S)
    if not m:
        raise UserError(f'{page}/index.html has no importmap')
    imports = json.loads(m.group(1))['imports']
    mapped = {}
    for key, target in imports.items():
        path = os.path.normpath(os.path.join(page, target))
        if key.endswith('/'):
            for name in sorted(os.listdir(path)):
                if name.endswith('.js'):
                    mapped[key + name] = data_url('text/javascript', read(os.path.join(path, name)))
            continue
        source = read(path)
        if key == 'three':
            core = b"'./three.core.js'"
            if core not in source:
                raise UserError(f'{path} does not import {core.decode()}: a three.js this '
                                'program does not know how to inline')
            source = source.replace(core, b"'three/core'")
            mapped['three/core'] = data_url('text/javascript',
                                            read(os.path.join(os.path.dirname(path), 'three.core.js')))
        mapped[key] = data_url('text/javascript', source)
    html = html.replace(m.group(0), '<script type="importmap">' +
                        json.dumps({'imports': mapped}) + '</script>')
    css = read(os.path.join(page, 'viewer.css')).decode('utf-8')
    html = html.replace('<link rel="stylesheet" href="viewer.css">', f'<style>{css}</style>')

    manifest_text = read(os.path.join(replay, 'manifest.json')).decode('utf-8')
    try:
        manifest = json.loads(manifest_text)
    except ValueError as e:
        raise UserError(f'{replay}/manifest.json is not JSON: {e}')
    blocks = ['<script type="application/json" id="replay:manifest.json">' +
              manifest_text.replace('</', '<\\/') + '</script>']
    for name, layer in sorted((manifest.get('layers') or {}).items()):
        file = layer.get('file') if isinstance(layer, dict) else None
        path = os.path.join(replay, file or '')
        if not file or not os.path.isfile(path):
            raise UserError(f'{replay}/manifest.json: layer "{name}" names file "{file}", '
                            'which is not there')
        blocks.append(f'<script type="application/octet-stream" id="replay:{file}">' +
                      base64.b64encode(read(path)).decode('ascii') + '</script>')
    main = '<script type="module" src="js/main.js"></script>'
    if main not in html:
        raise UserError(f'{page}/index.html does not load js/main.js as expected')
    if '<body>' not in html:
        raise UserError(f'{page}/index.html has no <body>')
    # The replay first in the body: the page's scripts find it there.
    html = html.replace('<body>', '<body>\n' + '\n'.join(blocks), 1)
    return html.replace(main, "<script type=\"module\">import 'spinner/main.js';</script>")


def main(argv):
    parser = argparse.ArgumentParser(prog=PROG, description=__doc__.split('\n\n')[0])
    parser.add_argument('dir', nargs='?', help="a study's output folder (holding replay/)")
    parser.add_argument('--port', default='0', help='the port on 127.0.0.1 (default 0: a free one)')
    parser.add_argument('--html', metavar='FILE', help='write one self-contained HTML file instead')
    parser.add_argument('--live', metavar='URL', help='serve the page on a live stream ws://HOST:PORT/live')
    args = parser.parse_args(argv)
    try:
        port = parse_port(args.port)
        page = page_dir()
        if args.live:
            if args.dir or args.html:
                raise UserError('--live takes no folder and no --html')
            if not re.match(r'^wss?://[^/\s]+(/\S*)?$', args.live):
                raise UserError(f'--live: "{args.live}" is not a WebSocket URL (ws://127.0.0.1:PORT/live)')
            serve(page, None, port, '?live=' + urllib.parse.quote(args.live, safe=''))
            return 0
        if not args.dir:
            raise UserError('give a study folder (DIR holding replay/) or --live URL')
        replay = os.path.realpath(replay_dir(args.dir))
        if args.html:
            html = self_contained_html(page, replay)
            try:
                with open(args.html, 'w', encoding='utf-8') as f:
                    f.write(html)
            except OSError as e:
                raise UserError(f'cannot write {args.html}: {e.strerror}')
            print(f'{PROG}: wrote {args.html} ({len(html.encode("utf-8"))} bytes)', flush=True)
            return 0
        serve(page, replay, port, '')
        return 0
    except UserError as e:
        print(f'{PROG}: {e}', file=sys.stderr)
        return 2


if __name__ == '__main__':
    sys.exit(main(sys.argv[1:]))
