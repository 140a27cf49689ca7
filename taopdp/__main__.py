from taopdp.cli import main

main()
