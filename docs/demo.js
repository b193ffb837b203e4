// The book's live demos: each <div class="quadflat-demo" data-preset="NAME"> (with
// data-set="PATH=VALUE;…" overrides, or data-scenario="…", a `#scenario=` link's value)
// becomes the browser playground in an iframe, opened on that preset, when it scrolls into
// view or is clicked. data-tab="NAME" picks the plot tab, data-open="SECTION;…" opens
// side-panel sections and data-inspector="on|off" shows or hides the flatness map, as the
// link's `&tab=`, `&open=` and `&inspector=` do. Pages with several demos therefore open as
// fast as pages with one, and a demo that leaves the view pauses its playback (so the
// demos on screen keep the cores), playing again when it comes back. The playground is
// the page the book ships beside (dist/index.html; the book is dist/docs/).
(() => {
  const root = typeof path_to_root === 'string' ? path_to_root : '';
  const list = (s) => (s ?? '').split(';').map((a) => a.trim()).filter((a) => a !== '');
  const hashOf = (d) => {
    const first = d.scenario ? `scenario=${d.scenario}` : `preset=${d.preset}`;
    const parts = [first, ...list(d.set).map((a) => `set=${encodeURIComponent(a)}`)];
    if (d.tab) parts.push(`tab=${encodeURIComponent(d.tab)}`);
    for (const s of list(d.open)) parts.push(`open=${encodeURIComponent(s)}`);
    if (d.inspector) parts.push(`inspector=${encodeURIComponent(d.inspector)}`);
    return `#${parts.join('&')}`;
  };
  const start = (div) => {
    if (div.dataset.started) return;
    div.dataset.started = 'yes';
    const frame = document.createElement('iframe');
    frame.src = `${root}../index.html?backend=${div.dataset.backend ?? 'auto'}${hashOf(div.dataset)}`;
    frame.title = div.dataset.title ?? 'the quadflat playground';
    frame.className = 'quadflat-demo-frame';
    div.replaceChildren(frame);
  };
  // Pauses (or plays again) a started demo's playback; a demo not yet running is left.
  const play = (div, on) => {
    const handle = div.querySelector('iframe')?.contentWindow?.quadflat?.handle;
    if (!handle) return;
    if (!on) {
      const st = JSON.parse(handle.state() ?? 'null');
      div.dataset.paused = st?.playing ? 'yes' : '';
      if (st?.playing) handle.set_playing(false);
    } else if (div.dataset.paused) {
      div.dataset.paused = '';
      handle.set_playing(true);
    }
  };
  const seen = new IntersectionObserver((entries) => {
    for (const e of entries) {
      if (e.isIntersecting) start(e.target);
      play(e.target, e.isIntersecting);
    }
  }, { rootMargin: '0px' });
  for (const div of document.querySelectorAll('.quadflat-demo')) {
    const note = document.createElement('button');
    note.type = 'button';
    note.className = 'quadflat-demo-start';
    note.textContent = `▶ ${div.dataset.title ?? div.dataset.preset} (live: starts when in view, or click)`;
    note.addEventListener('click', () => start(div));
    div.replaceChildren(note);
    seen.observe(div);
  }
})();
