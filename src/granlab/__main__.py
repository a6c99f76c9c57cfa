from granlab.cli import main

raise SystemExit(main())
